//! The scenario parser on arbitrary text (fuzzing on the stable toolchain):
//! `Scenario::parse`, `from_json` and `from_toml` on arbitrary bytes, on arbitrary Unicode,
//! on the reference scenarios (JSON and TOML) cut, spliced and sprinkled with tokens, and
//! on deeply nested documents. Each returns `Ok` or an `Error::Parse` with a one-line
//! message, never a panic or a stack overflow; a text that parses is taken on through
//! validation and the planner, whose `Ok` must be finite.

use std::sync::atomic::{AtomicUsize, Ordering};

use batting_format::Scenario;
use batting_planner::{Error, plan};
use e2e_tests::floats::plan_non_finite;
use e2e_tests::reference_text;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

const CASES: u32 = 256;

/// The Sec. 6.1 scenario in TOML, with the optional tables, as the CLI accepts it.
const PAPER_TOML: &str = r#"method = "full"
contact = "radius-aware"

[ball]
position = [1.2, 0.7, 0.9]
velocity = [-3.0, 0.2, 1.5]
spin = [0.0, 150.0, 0.0]

[impact]
time = 0.5

[target]
position = [1.9, 0.8, 0.02]
flight_time = 0.6
spin = { y = -100.0, z = 0.0 }

[paddle]
position = [0.0, 0.0, 0.0]
orientation = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
velocity = [0.0, 0.0, 0.0]
angular_velocity = [0.0, 0.0, 0.0]

[parameters]
rho = 1.184
epsilon = 0.02

[paddle_limits]
max_speed = 50.0
"#;

/// Pieces of the formats' syntax and of the scenario's vocabulary, spliced into the texts.
const TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "=",
    "\"",
    "'",
    "\n",
    "[[",
    "]]",
    "null",
    "true",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "1e999",
    "-1e999",
    "1e-400",
    "-0",
    "0x10",
    "1_000",
    "NaN",
    "Infinity",
    "\"time\"",
    "\"plane_x\"",
    "\"workspace\"",
    "\"track\"",
    "[[ball.track]]",
    "t = 0.1",
    "z_min = 0",
    "[impact.workspace]",
    "\"paddle\"",
    "\u{0}",
    "\u{feff}",
    "é",
    "\\u0000",
    "\\ud800",
    "#",
    "0.",
    ".5",
    "1e",
    "--1",
    "[1,2,3]",
    "{}",
    "[]",
];

fn texts() -> Vec<String> {
    vec![
        reference_text("paper-6-1.json"),
        reference_text("moving-paddle-example.json"),
        PAPER_TOML.to_owned(),
    ]
}

/// One edit of a text (positions taken modulo its length).
#[derive(Debug, Clone)]
enum Edit {
    Truncate(usize),
    Delete(usize, usize),
    Insert(usize, String),
    Token(usize, usize),
    Duplicate(usize, usize),
    Byte(usize, u8),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 1usize..40).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), ".{0,8}").prop_map(|(a, s)| Edit::Insert(a, s)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, k)| Edit::Token(a, k)),
        (any::<usize>(), 1usize..80).prop_map(|(a, n)| Edit::Duplicate(a, n)),
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Edit::Byte(a, b)),
    ]
}

/// Applies the edits to the bytes of `text`; the result need not be UTF-8.
fn mutate(text: &str, edits: &[Edit]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for e in edits {
        let n = b.len().max(1);
        match e {
            Edit::Truncate(a) => b.truncate(a % n),
            Edit::Delete(a, k) => {
                let a = (a % n).min(b.len());
                let end = (a + k).min(b.len());
                b.drain(a..end);
            }
            Edit::Insert(a, s) => {
                let a = (a % n).min(b.len());
                b.splice(a..a, s.bytes());
            }
            Edit::Token(a, k) => {
                let a = (a % n).min(b.len());
                b.splice(a..a, TOKENS[*k].bytes());
            }
            Edit::Duplicate(a, k) => {
                let a = (a % n).min(b.len());
                let end = (a + k).min(b.len());
                let piece = b[a..end].to_vec();
                b.splice(a..a, piece);
            }
            Edit::Byte(a, v) => {
                if !b.is_empty() {
                    let a = a % b.len();
                    b[a] = *v;
                }
            }
        }
    }
    b
}

/// Parses `text` all three ways and takes what parses through the planner. Returns whether
/// some parse succeeded.
fn check(text: &str) -> Result<bool, TestCaseError> {
    let mut parsed = false;
    for r in [
        Scenario::parse(text),
        Scenario::from_json(text),
        Scenario::from_toml(text),
    ] {
        match r {
            Ok(s) => {
                parsed = true;
                let Ok(req) = s.to_request() else { continue };
                if let Ok(p) = plan(&req) {
                    let bad = plan_non_finite(&p, 20);
                    prop_assert!(bad.is_empty(), "non-finite plan of {text:?}: {bad:?}");
                }
            }
            Err(Error::Parse(m)) => {
                prop_assert!(!m.is_empty() && !m.contains('\n'), "message {m:?}");
            }
            Err(e) => prop_assert!(false, "a parse failed with a non-parse error: {e}"),
        }
    }
    Ok(parsed)
}

fn runner(seed: u64) -> TestRunner {
    TestRunner::new(Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    })
}

#[test]
fn arbitrary_bytes() {
    let ran = AtomicUsize::new(0);
    runner(0xb17e5)
        .run(&prop::collection::vec(any::<u8>(), 0..600), |bytes| {
            ran.fetch_add(1, Ordering::Relaxed);
            check(&String::from_utf8_lossy(&bytes))?;
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.into_inner(), CASES as usize);
}

#[test]
fn arbitrary_unicode() {
    let ran = AtomicUsize::new(0);
    runner(0x0dd_c0de)
        .run(&any::<String>(), |text| {
            ran.fetch_add(1, Ordering::Relaxed);
            check(&text)?;
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.into_inner(), CASES as usize);
}

#[test]
fn edited_scenarios() {
    let texts = texts();
    let ran = AtomicUsize::new(0);
    let parsed = AtomicUsize::new(0);
    runner(0xed17)
        .run(
            &(0..texts.len(), prop::collection::vec(edit(), 1..5)),
            |(k, edits)| {
                ran.fetch_add(1, Ordering::Relaxed);
                let bytes = mutate(&texts[k], &edits);
                if check(&String::from_utf8_lossy(&bytes))? {
                    parsed.fetch_add(1, Ordering::Relaxed);
                }
                Ok(())
            },
        )
        .unwrap();
    assert_eq!(ran.into_inner(), CASES as usize);
    // Some edits leave a scenario (a changed digit, a duplicated space), so the path past
    // the parser is taken too.
    assert!(parsed.into_inner() > 0, "no edited scenario parsed");
}

#[test]
fn the_unedited_texts_parse() {
    // The mutation test starts from scenarios that parse and plan.
    for t in texts() {
        let s = Scenario::parse(&t).unwrap();
        plan(&s.to_request().unwrap()).unwrap();
    }
}

/// Deeply nested documents, up to the CLI's 1 MiB input bound: the parsers' recursion must
/// stop with an error, not overflow the stack (which would abort the process, past any
/// panic handler).
#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    const DEPTH: usize = 100_000;
    let open = |s: &str| s.repeat(DEPTH);
    let cases = [
        format!("{}{}", open("["), open("]")),
        open("["),
        format!("{{\"ball\": {}", open("[")),
        format!("{}1{}", open("{\"a\":"), open("}")),
        format!("a = {}", open("[")),
        format!("a = {}1{}", open("["), open("]")),
        format!("a = {}1{}", open("{b="), open("}")),
        format!("{}a = 1", open("a.").trim_end_matches('.')),
        format!("{} = 1", vec!["a"; DEPTH].join(".")),
        format!("[{}]\nx = 1", vec!["a"; DEPTH].join(".")),
    ];
    for text in &cases {
        for r in [
            Scenario::parse(text),
            Scenario::from_json(text),
            Scenario::from_toml(text),
        ] {
            match r {
                Err(Error::Parse(m)) => assert!(!m.contains('\n'), "{m}"),
                other => panic!("expected a parse error, got {other:?}"),
            }
        }
    }
}
