//! A huge file of garbage is refused from its first bytes, without being
//! read into memory (issue 16). Alone in its test binary: it measures the
//! process's peak resident memory, which other tests would raise.

#[test]
fn a_gigabyte_of_zeros_is_refused_with_flat_memory() {
    let dir = std::env::temp_dir().join(format!("rbfskel-zeros-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let before = rbfskel_pipeline::system::peak_rss_bytes().expect("Linux /proc");
    for ext in ["obj", "off", "ply", "stl"] {
        let path = dir.join(format!("zeros.{ext}"));
        // A sparse file: 1 GiB of zeros that costs no disk.
        std::fs::File::create(&path).unwrap().set_len(1 << 30).unwrap();
        let err = rbfskel_mesh::read(&path).expect_err("zeros are no mesh").to_string();
        assert!(err.contains(&format!("zeros.{ext}")) && !err.contains('\n'), "{err}");
        std::fs::remove_file(&path).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
    let grown = rbfskel_pipeline::system::peak_rss_bytes().unwrap().saturating_sub(before);
    assert!(grown < 64 << 20, "peak memory grew by {} MiB", grown >> 20);
}
