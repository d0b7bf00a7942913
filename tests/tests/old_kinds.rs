//! The four two-joint kinds run bit for bit as they did before serial bases existed: the CSVs
//! of the paper's four Section 7 runs (an RR base) and of the paper's gravity tracking run on an
//! RP, a PR and a PP base hash to the digests of the CSVs that `xynr paper` and `xynr run` wrote
//! at commit 2bedeea, the last commit of the code before serial bases (the same bytes: every
//! digest was taken from that build's files). A change meant to alter these runs re-derives the
//! digests (`cargo test -p xynr-tests --test old_kinds -- --nocapture` prints them) and says why in
//! its commit; a change that alters them unmeant is a bug.

use runtime::app::paper::SCENARIOS;
use runtime::app::{resolve, run, Scenario};

/// FNV-1a, 64 bits: a digest written out in full here, so that it cannot change with a library.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The CSV of one run of `text`, as `xynr run` writes it.
fn csv(file: &str, text: &str) -> Vec<u8> {
    let r = resolve(&Scenario::parse(file, text).unwrap()).unwrap();
    let mut out = Vec::new();
    let s = run(&r, runtime::maps::Impl::Auto, &mut out).unwrap();
    assert_eq!(s.status(), "ok", "{file}");
    out
}

/// The paper's gravity tracking run on another two-joint kind: its `base` line replaced.
fn on_kind(name: &str, base: &str) -> (String, String) {
    let (_, text) = SCENARIOS
        .iter()
        .find(|(f, _)| f.starts_with("paper-tracking-gravity"))
        .unwrap();
    let rr = "base = { kind = \"RR\", links = [3.5, 2.5], elbow = \"right\" }";
    assert!(text.contains(rr) && text.contains("name = \"paper-tracking-gravity\""));
    let text = text
        .replace(rr, base)
        .replace("name = \"paper-tracking-gravity\"", &format!("name = \"{name}\""));
    (format!("{name}.toml"), text)
}

#[test]
fn the_two_joint_kinds_write_the_csvs_of_the_code_before_serial_bases() {
    let want: [(&str, u64, usize); 7] = [
        ("paper-planning-no-gravity", 0xe1dc_4a2e_1ca1_b5ce, 8311750),
        ("paper-tracking-no-gravity", 0xa856_6a2d_5da1_8582, 8268074),
        ("paper-planning-gravity", 0xa984_d175_4c2e_153c, 8437743),
        ("paper-tracking-gravity", 0x08b0_60f4_2bef_77d1, 8406738),
        ("kind-rp", 0x259c_99e9_a1ae_b563, 8376340),
        ("kind-pr", 0x9203_4f8e_3c66_e974, 8435997),
        ("kind-pp", 0xcde8_9b77_209d_a15a, 8424826),
    ];
    let mut runs: Vec<(String, String)> = SCENARIOS.iter().map(|(f, t)| (f.to_string(), t.to_string())).collect();
    runs.push(on_kind("kind-rp", "base = { kind = \"RP\" }"));
    runs.push(on_kind(
        "kind-pr",
        "base = { kind = \"PR\", links = [2.5], elbow = \"right\" }",
    ));
    runs.push(on_kind("kind-pp", "base = { kind = \"PP\" }"));
    let mut wrong = Vec::new();
    for ((file, text), (name, digest, len)) in runs.iter().zip(want) {
        assert!(file.starts_with(name), "{file} against {name}");
        let bytes = csv(file, text);
        let got = fnv1a(&bytes);
        println!("(\"{name}\", 0x{got:016x}, {}),", bytes.len());
        if (got, bytes.len()) != (digest, len) {
            wrong.push(format!(
                "{name}: {} bytes, digest {got:016x}; before serial bases {len} bytes, {digest:016x}",
                bytes.len()
            ));
        }
    }
    assert!(wrong.is_empty(), "CSVs changed:\n{}", wrong.join("\n"));
}
