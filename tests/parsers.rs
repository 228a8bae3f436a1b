//! Parsers a user's file reaches never panic or hang: random and mutated bytes give a value
//! or an error (bounded case counts, so CI stays fast), and the broken files found by hand
//! give one clear error each.

use llnf_track::TrackerConfig;
use llnf_track::eval::formats::parse_box_line;
use llnf_track::frame::Y4mReader;
use proptest::prelude::*;

/// Read a whole Y4M stream: header, then every frame until the end or the first error.
fn read_y4m(bytes: &[u8]) -> Result<usize, String> {
    let mut r = Y4mReader::new(std::io::Cursor::new(bytes), "test").map_err(|e| e.to_string())?;
    let mut n = 0;
    while let Some(f) = r.next_frame() {
        f.map_err(|e| e.to_string())?;
        n += 1;
    }
    Ok(n)
}

fn header_tokens() -> impl Strategy<Value = String> {
    let tok = prop_oneof![
        "W[0-9]{0,8}",
        "H[0-9]{0,8}",
        "C(420|422|444|mono|420p10|444p12|420jpeg|x)",
        "F[0-9]{1,3}:[0-9]",
        "I[pt?]",
        "A[0-9]:[0-9]",
        "\\PC{0,3}",
    ];
    prop::collection::vec(tok, 0..7).prop_map(|t| format!("YUV4MPEG2 {}\n", t.join(" ")))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn y4m_random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = read_y4m(&bytes);
    }

    #[test]
    fn y4m_headers_and_truncated_frames_never_panic(
        header in header_tokens(),
        body in prop::collection::vec(any::<u8>(), 0..300),
        frame_marker in any::<bool>(),
    ) {
        let mut s = header.into_bytes();
        if frame_marker {
            s.extend_from_slice(b"FRAME\n");
        }
        s.extend(body);
        let _ = read_y4m(&s);
    }

    #[test]
    fn annotation_lines_never_panic(line in "\\PC{0,60}") {
        let _ = parse_box_line(&line);
    }

    #[test]
    fn annotation_numbers_never_panic(
        v in prop::collection::vec(prop_oneof![any::<f32>().prop_map(|f| f.to_string()), "[-0-9.eEinfaN]{0,8}"], 0..6),
        sep in "[,\\t ;]",
    ) {
        let line = v.join(&sep);
        if let Ok(Some(b)) = parse_box_line(&line) {
            // a box read is a usable one
            prop_assert!(b.w > 0.0 && b.h > 0.0 && b.x.is_finite() && b.y.is_finite());
        }
    }

    #[test]
    fn targets_files_never_panic(text in "\\PC{0,200}") {
        let _ = llnf_track::multi::parse_targets(&text);
    }

    #[test]
    fn targets_lines_give_usable_targets_or_a_line_number(
        lines in prop::collection::vec(
            prop::collection::vec(prop_oneof![
                any::<u32>().prop_map(|v| v.to_string()),
                any::<f32>().prop_map(|f| f.to_string()),
                "[-0-9.eEinfaN#]{0,6}",
            ], 0..8).prop_map(|v| v.join(",")),
            0..6),
    ) {
        let text = lines.join("\n");
        match llnf_track::multi::parse_targets(&text) {
            Ok(ts) => {
                for t in &ts {
                    prop_assert!(t.bbox.w > 0.0 && t.bbox.h > 0.0 && t.bbox.x.is_finite());
                    prop_assert!(t.line >= 1 && t.line <= lines.len());
                }
                let mut ids: Vec<u32> = ts.iter().map(|t| t.id).collect();
                ids.sort_unstable();
                ids.dedup();
                prop_assert_eq!(ids.len(), ts.len());
            }
            Err((line, msg)) => {
                prop_assert!(line <= lines.len());
                prop_assert!(!msg.is_empty());
            }
        }
    }

    #[test]
    fn set_never_panics_and_leaves_a_valid_config(
        name in prop_oneof![
            Just("radius".to_string()), Just("clusters".to_string()), Just("cf_merge".to_string()),
            Just("hue".to_string()), Just("seed".to_string()), Just("sampling_inside".to_string()),
            "[a-z_]{0,12}",
        ],
        value in "\\PC{0,12}",
    ) {
        let mut c = TrackerConfig::default();
        if c.set(&name, &value).is_ok() {
            // a value set is in its range: only a cross-field check may still refuse it,
            // with a message that names the field
            if let Err(e) = c.validate() {
                prop_assert!(e.to_string().contains(&format!("{name} = ")), "{}: {}", name, e);
            }
        } else {
            prop_assert_eq!(c, TrackerConfig::default());
        }
    }
}

/// The broken files found by hand, each a clear error and no panic or abort.
#[test]
fn broken_y4m_files_found_by_hand() {
    // a header token that starts with a non-ASCII byte (it panicked in split_at)
    let e = read_y4m("YUV4MPEG2 W4 H4 F25:1 C420 é\nFRAME\n".as_bytes()).unwrap_err();
    assert!(e.contains("truncated frame"), "{e}");
    // 1000000 x 1000000 (it aborted allocating 1.5 TB)
    let e = read_y4m(b"YUV4MPEG2 W1000000 H1000000 F25:1 C420\nFRAME\n").unwrap_err();
    assert!(
        e.contains("frame size 1000000x1000000 is beyond what is read"),
        "{e}"
    );
    // 10-bit, as ffmpeg -pix_fmt yuv420p10le writes (it was read as 8-bit, misaligned)
    let e = read_y4m(b"YUV4MPEG2 W4 H4 F25:1 C420p10\nFRAME\n").unwrap_err();
    assert!(
        e.contains("more than 8 bits per sample is not supported"),
        "{e}"
    );
    // a valid 2-frame 4:2:0 stream still reads
    let mut s = b"YUV4MPEG2 W4 H2 F25:1 C420jpeg\n".to_vec();
    for _ in 0..2 {
        s.extend_from_slice(b"FRAME\n");
        s.extend(std::iter::repeat_n(128u8, 4 * 2 + 2 * 2));
    }
    assert_eq!(read_y4m(&s), Ok(2));
}
