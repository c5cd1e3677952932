//! Map readers and writers on adversarial and random input: every call returns a value or an
//! `Error`, never a panic; what is written reads back the same.

use discoverage::grid::{state, GridSpec, Neighbourhood};
use discoverage::map::generate::generate;
use discoverage::map::ros::{decode_image, parse_yaml, ImageFormat, Interpretation, Mode};
use discoverage::{OccupancyMap, Vec2};
use proptest::prelude::*;

fn interpretation() -> impl Strategy<Value = Interpretation> {
    (0u8..3, any::<bool>(), 0.0f64..=1.0, 0.0f64..=1.0).prop_map(|(m, negate, a, b)| {
        Interpretation {
            mode: [Mode::Trinary, Mode::Scale, Mode::Raw][m as usize],
            negate,
            occupied_thresh: a.max(b),
            free_thresh: a.min(b),
        }
    })
}

/// Bytes that start like an image, so that the parsers get past the magic number.
fn image_like() -> impl Strategy<Value = Vec<u8>> {
    let tail = prop::collection::vec(any::<u8>(), 0..200);
    prop_oneof![
        tail.clone(),
        tail.clone().prop_map(|t| [b"P5".as_slice(), &t].concat()),
        tail.clone().prop_map(|t| [b"P2".as_slice(), &t].concat()),
        (1u32..40, 1u32..40, 1u32..300, tail.clone())
            .prop_map(|(w, h, m, t)| { [format!("P5\n{w} {h}\n{m}\n").as_bytes(), &t].concat() }),
        (1u32..10, 1u32..10, prop::collection::vec(0u32..300, 0..120)).prop_map(|(w, h, v)| {
            let body: Vec<String> = v.iter().map(|x| x.to_string()).collect();
            format!("P2 {w} {h} 255\n{}", body.join(" ")).into_bytes()
        }),
        tail.prop_map(|t| [b"\x89PNG\r\n\x1a\n".as_slice(), &t].concat()),
    ]
}

fn yaml_like() -> impl Strategy<Value = String> {
    let keys = prop::sample::select(vec![
        "image",
        "resolution",
        "origin",
        "negate",
        "mode",
        "occupied_thresh",
        "free_thresh",
        "other",
        "",
    ]);
    let values = prop::sample::select(vec![
        "a.pgm",
        "0.05",
        "[0, 0, 0]",
        "[1, 2",
        "[1, 2, 3, 4]",
        "'q''s'",
        "\"x\\\"y\"",
        "\"open",
        "1",
        "true",
        "nan",
        "-1e309",
        "trinary",
        "raw",
        "",
        "# c",
        "{a: b}",
    ]);
    prop_oneof![
        any::<String>(),
        prop::collection::vec((keys, values, any::<bool>()), 0..10).prop_map(|lines| {
            lines
                .iter()
                .map(|(k, v, indent)| format!("{}{k}: {v}\n", if *indent { " " } else { "" }))
                .collect()
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn image_readers_never_panic(bytes in image_like(), how in interpretation()) {
        let _ = decode_image(&bytes, "fuzz");
        let _ = OccupancyMap::from_image_bytes(&bytes, "fuzz", 0.1, Vec2::zeros(), &how);
    }

    #[test]
    fn the_yaml_reader_never_panics(text in yaml_like()) {
        let _ = parse_yaml(&text, "fuzz.yaml");
        let _ = OccupancyMap::from_ros_yaml_str(&text, "fuzz.yaml", |_| {
            Ok((b"P5 1 1 255\n\x00".to_vec(), "i".into()))
        });
    }

    #[test]
    fn every_pixel_has_a_value_map_server_could_give(
        pixel in prop::collection::vec(any::<u8>(), 1..=4),
        how in interpretation(),
    ) {
        let v = how.occupancy_value(&pixel);
        if how.mode == Mode::Raw {
            prop_assert!((0..=255).contains(&v));
        } else {
            prop_assert!(v == -1 || (0..=100).contains(&v));
        }
    }

    #[test]
    fn a_written_map_reads_back_the_same(
        nx in 1usize..30,
        ny in 1usize..30,
        cells in prop::collection::vec(0u8..3, 900),
        ox in -1e4f64..1e4,
        oy in -1e4f64..1e4,
        resolution in 1e-3f64..10.0,
        png in any::<bool>(),
    ) {
        let spec = GridSpec::new(Vec2::new(ox, oy), resolution, nx, ny).unwrap();
        let map = OccupancyMap::from_states(spec, cells[..nx * ny].to_vec()).unwrap();
        let format = if png { ImageFormat::Png } else { ImageFormat::Pgm };
        let files = map.ros_files("m.yaml", format).unwrap();
        let yaml = String::from_utf8(files[0].1.clone()).unwrap();
        let image = files[1].1.clone();
        let image_name = files[1].0.clone();
        let back = OccupancyMap::from_ros_yaml_str(&yaml, "m.yaml", |name| {
            if name == image_name {
                Ok((image, name.to_string()))
            } else {
                Err(discoverage::Error::param("image", name.to_string()))
            }
        })
        .unwrap();
        prop_assert_eq!(back, map);
    }

    #[test]
    fn reachable_cells_are_free_and_four_reach_no_more_than_eight(
        nx in 1usize..20,
        ny in 1usize..20,
        cells in prop::collection::vec(prop::sample::select(vec![0u8, 1, 1, 1, 2]), 400),
        pick in any::<prop::sample::Index>(),
    ) {
        let spec = GridSpec::new(Vec2::zeros(), 0.5, nx, ny).unwrap();
        let map = OccupancyMap::from_states(spec, cells[..nx * ny].to_vec()).unwrap();
        let free: Vec<usize> = (0..nx * ny).filter(|&k| map.states()[k] == state::FREE).collect();
        prop_assume!(!free.is_empty());
        let start = spec.centre(free[pick.index(free.len())]);
        let four = map.reachable_free(&[start], Neighbourhood::Four).unwrap();
        let eight = map.reachable_free(&[start], Neighbourhood::Eight).unwrap();
        for k in 0..nx * ny {
            prop_assert!(!four[k] || eight[k]);
            prop_assert!(!eight[k] || map.states()[k] == state::FREE);
        }
        // Closed: no free side neighbour of a reached cell is left out.
        for k in (0..nx * ny).filter(|&k| four[k]) {
            let (x, y) = (k % nx, k / nx);
            for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                if xx >= 0 && yy >= 0 && (xx as usize) < nx && (yy as usize) < ny {
                    let j = yy as usize * nx + xx as usize;
                    prop_assert!(four[j] || map.states()[j] != state::FREE);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn generators_never_panic_on_any_parameter(
        kind in prop::sample::select(vec!["office", "cave", "maze", "random_obstacles"]),
        seed in any::<u64>(),
        width in prop_oneof![Just(f64::NAN), Just(-1.0), 0.1f64..15.0],
        height in 0.1f64..15.0,
        resolution in prop_oneof![Just(0.0), 0.05f64..1.0],
        a in prop_oneof![Just(f64::INFINITY), -1.0f64..6.0],
        b in -1.0f64..6.0,
    ) {
        let params: &[(&str, f64)] = match kind {
            "office" => &[("room_size", a), ("corridor_width", b), ("door_width", a)],
            "cave" => &[("feature_size", b), ("fill", a / 8.0)],
            "maze" => &[("corridor_width", a), ("wall_thickness", b)],
            _ => &[("density", a / 8.0), ("min_size", b), ("max_size", a)],
        };
        let mut all = vec![("width", width), ("height", height), ("resolution", resolution)];
        all.extend_from_slice(params);
        if let Ok(m) = generate(kind, seed, &all) {
            prop_assert!(m.counts().free > 0);
            prop_assert_eq!(m.counts().unknown, 0);
        }
    }
}
