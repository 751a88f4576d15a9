//! Golden outputs: the binary's public outputs, byte for byte. A change to any of them is a
//! change of a public interface or of a number, and must be made on purpose (regenerate the
//! file with the command in its test and say why in the change).
//!
//! History: written by the 0.1.0 build (before the top layer was split into crates; the
//! files stayed as they were through the split). Regenerated after the cold-plan speed work
//! (the shooting BVP started by Newton, the backward solve's coarse steering flights),
//! which stops the iterative solves at other iterates inside the same tolerances. The schema did not
//! change, nor any count, outcome or string; the numbers moved, at most (old against new,
//! every number of each file compared):
//! - plans: costs by 6.3e-8 (paper Sec. 6.1: 1.4e-8), i.e. 1.6e-10 relative (the cost
//!   quadrature's rtol is 1e-10); command accelerations by 2.3e-8 m/s² (5.3e-9), spin
//!   after impact 2.7e-9 rad/s (2.1e-10), velocities 8.1e-10 m/s, landing point 3.2e-10 m,
//!   orientations 7.7e-11, positions 4.2e-11 m;
//! - simulations: landing point 3.2e-10 m, landing time 1.2e-10 s (the backward solve's
//!   landing tolerance is 1e-9 m);
//! - robustness study: nominal landing error 3.2e-10 m, landing-error percentiles 8.1e-11 m;
//! - serves batch (2,704 serves, both modes; the same outcome for every serve): spin after
//!   impact 6.0e-9 rad/s, velocity after 2.0e-9 m/s, landing error 1.1e-9 m (the largest
//!   landing error is 1.15e-9 m now, 1.22e-9 m before), impact time 1.6e-12 s.
//!
//! Regenerated again after the backward solve's chord steps and its coarse flights only two
//! steps from landing (and the early-contact check reading the hybrid path where one covers
//! the arc), which again stop the backward solve at other iterates inside its 1e-9 m
//! tolerance. No count, outcome or string changed (the serves batch: every serve's outcome
//! and reason as in the build before the cold-plan speed work); the numbers moved, at most:
//! plans' costs by 6.2e-8 (paper Sec. 6.1: 1.4e-8), command accelerations 2.3e-8 m/s²
//! (5.3e-9), spin after impact 2.7e-9 rad/s, velocity after impact 8.1e-10 m/s;
//! simulations' landing point 3.2e-10 m, landing time 1.2e-10 s; the robustness study's
//! nominal landing error 3.2e-10 m, landing-error percentiles 8.0e-11 m.
//!
//! Kept small: the plans at a 20 Hz command rate, a 200-trial study, and, for the batch over
//! the 2,704 DeepMind serves (1-2 MB of output per mode), only the SHA-256 of the output.

use std::path::{Path, PathBuf};
use std::process::Command;

fn shared(rel: &str) -> PathBuf {
    test_support::shared_dir().join(rel)
}

fn golden(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn batting(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_batting"))
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "batting {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn reference(name: &str) -> String {
    shared(&format!("reference/{name}.json"))
        .to_string_lossy()
        .into_owned()
}

/// Compares with the golden file, showing the first differing line.
fn assert_golden(actual: &str, name: &str) {
    let expected = golden(name);
    if actual != expected {
        let line = actual
            .lines()
            .zip(expected.lines())
            .position(|(a, e)| a != e)
            .unwrap_or(actual.lines().count().min(expected.lines().count()));
        panic!(
            "{name} differs from the golden output at line {}:\n  now: {:?}\n  was: {:?}",
            line + 1,
            actual.lines().nth(line),
            expected.lines().nth(line)
        );
    }
}

#[test]
fn plans_match_the_golden_files() {
    for name in ["paper-6-1", "moving-paddle-example"] {
        let out = batting(&[
            "plan",
            &reference(name),
            "--json",
            "--no-timing",
            "--rate",
            "20",
        ]);
        assert_golden(&out, &format!("plan-{name}-20hz.json"));
    }
}

#[test]
fn simulations_match_the_golden_files() {
    for name in ["paper-6-1", "moving-paddle-example"] {
        let out = batting(&["simulate", &reference(name), "--json"]);
        assert_golden(&out, &format!("simulate-{name}.json"));
    }
}

#[test]
fn the_robustness_study_matches_its_golden_file() {
    let out = batting(&[
        "robustness",
        &reference("paper-6-1"),
        "--trials",
        "200",
        "--json",
        "--no-timing",
    ]);
    assert_golden(&out, "robustness-paper-6-1-200.json");
}

#[test]
fn the_schema_matches_its_golden_file() {
    assert_golden(&batting(&["schema", "--json"]), "schema.json");
}

#[test]
fn the_serves_batch_matches_its_golden_digests() {
    let serves = shared("data/deepmind/serves.json")
        .to_string_lossy()
        .into_owned();
    let digests = golden("batch-serves.sha256");
    for (mode, args) in [
        ("batch-plane.json", vec!["--impact-plane", "-0.2"]),
        (
            "batch-ws.json",
            vec!["--workspace=-0.4,-0.2,0.1,0.4,1.725,0.8"],
        ),
    ] {
        let mut all = vec![
            "batch",
            &serves,
            "--frame",
            "deepmind",
            "--json",
            "--no-timing",
        ];
        all.extend(args.iter().copied());
        let out = batting(&all);
        let expected = digests
            .lines()
            .find_map(|l| l.strip_suffix(&format!("  {mode}")))
            .unwrap_or_else(|| panic!("no digest for {mode}"));
        assert_eq!(hex(&sha256(out.as_bytes())), expected, "{mode}");
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 (FIPS 180-4). Written here because no hash crate is among the workspace's
/// vendored dependencies, and a golden digest needs nothing faster than this.
fn sha256(data: &[u8]) -> [u8; 32] {
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    let mut msg = data.to_vec();
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&((data.len() as u64) * 8).to_be_bytes());
    for block in msg.chunks(64) {
        let mut w = [0u32; 64];
        for i in 0..16 {
            w[i] = u32::from_be_bytes(block[4 * i..4 * i + 4].try_into().unwrap());
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16]
                .wrapping_add(s0)
                .wrapping_add(w[i - 7])
                .wrapping_add(s1);
        }
        let [mut a, mut b, mut c, mut d, mut e, mut f, mut g, mut hh] = h;
        for i in 0..64 {
            let s1 = e.rotate_right(6) ^ e.rotate_right(11) ^ e.rotate_right(25);
            let ch = (e & f) ^ (!e & g);
            let t1 = hh
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = a.rotate_right(2) ^ a.rotate_right(13) ^ a.rotate_right(22);
            let maj = (a & b) ^ (a & c) ^ (b & c);
            let t2 = s0.wrapping_add(maj);
            hh = g;
            g = f;
            f = e;
            e = d.wrapping_add(t1);
            d = c;
            c = b;
            b = a;
            a = t1.wrapping_add(t2);
        }
        for (x, y) in h.iter_mut().zip([a, b, c, d, e, f, g, hh]) {
            *x = x.wrapping_add(y);
        }
    }
    let mut out = [0u8; 32];
    for (i, x) in h.iter().enumerate() {
        out[4 * i..4 * i + 4].copy_from_slice(&x.to_be_bytes());
    }
    out
}

#[test]
fn sha256_gives_the_standards_digests() {
    // FIPS 180-4 examples (NIST's "abc" and two-block messages) and the empty message.
    assert_eq!(
        hex(&sha256(b"abc")),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
    assert_eq!(
        hex(&sha256(
            b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"
        )),
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
    );
    assert_eq!(
        hex(&sha256(b"")),
        "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
    );
}
