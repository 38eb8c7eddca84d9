//! The `rigkit` binary end to end: exit status and messages.

use std::process::Command;

#[test]
fn info_on_a_truncated_glb_exits_1_with_the_message() {
    // A GLB header that promises 1000 bytes, followed by a few.
    let mut bytes = b"glTF".to_vec();
    bytes.extend(2u32.to_le_bytes());
    bytes.extend(1000u32.to_le_bytes());
    bytes.extend([0u8; 20]);
    let dir = std::env::temp_dir().join(format!("rigkit-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("truncated.glb");
    std::fs::write(&path, &bytes).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .arg("info")
        .arg(&path)
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(
        stderr.starts_with("rigkit: ")
            && stderr.contains(
                "truncated.glb: GLB header: truncated GLB: header says 1000 bytes, the file has 32"
            ),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
}
