//! Fuzzed readers: valid scenario files, dataset CSVs with their sidecars, shard sets and
//! model files, mutated (truncation, bit flips, inserted and deleted bytes, wrong JSON types,
//! NaN, infinities and huge numbers, missing, repeated and unknown fields, missing and
//! repeated CSV rows and columns), then read. Every case must return (no panic), refuse with
//! one line naming the file, and write nothing beside the input.
//!
//! Each case has its own seed, printed with any failure; `ELASTOSS_FUZZ_SEED=S
//! ELASTOSS_FUZZ_CASES=1` replays that one case, and the failing input is saved to a
//! temporary folder. `ELASTOSS_FUZZ_CASES` sets the cases per reader (10000 by default).

mod common;
use common::env_number;
use common::listing;

use elastoss::dataset::{self, Checksum, Dataset, GenerateOptions, Shard};
use elastoss::model::{InverseModel, Model};
use elastoss::scenario::Scenario;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use serde_json::Value;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Cases per reader unless `ELASTOSS_FUZZ_CASES` says otherwise.
const DEFAULT_CASES: usize = 10_000;

/// The seed of case `k` of a run from `seed`: case 0's is `seed` itself, so that a case's
/// seed replays it as a run of one.
fn case_seed(seed: u64, k: usize) -> u64 {
    seed.wrapping_add((k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

fn clear(dir: &Path) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            std::fs::remove_dir_all(&path).unwrap();
        } else {
            std::fs::remove_file(&path).unwrap();
        }
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(not a string)".to_string())
}

/// One case: the files of the case folder, and which of them an error may name.
struct Trial {
    files: Vec<(String, Vec<u8>)>,
    /// File names (in the case folder) of which an error must name one.
    named: Vec<String>,
    /// Whether the error must also say where in the file: the path followed by ':'
    /// ("PATH: field: reason", "PATH:LINE: reason").
    with_place: bool,
    /// Refusals about the inputs as a whole, which name no file (a missing shard).
    about_all: &'static [&'static str],
}

/// Reads `cases` mutated inputs made by `make` with `read` (given the case folder), and
/// fails with every problem found: a panic, an error that is not one line or does not name
/// the file, a file written beside the input. `read` returns the names of the files it
/// wrote on success (a merge's output).
fn fuzz(
    name: &str,
    default_seed: u64,
    mut make: impl FnMut(&mut StdRng) -> Trial,
    read: impl Fn(&Path, &Trial) -> elastoss::Result<Vec<String>>,
) {
    let cases = env_number("ELASTOSS_FUZZ_CASES").map_or(DEFAULT_CASES, |n| n as usize);
    let seed = env_number("ELASTOSS_FUZZ_SEED").unwrap_or(default_seed);
    let dir = common::scratch_in_memory("fuzz", name);
    // Straight to the process's stderr, past the test harness's capture: if a case aborts
    // the process (an allocation failure cannot be caught), this says how to replay it.
    let _ = writeln!(
        std::io::stderr(),
        "fuzz {name}: {cases} cases from seed {seed:#x}, inputs in {}",
        dir.display()
    );
    let mut failures = Vec::new();
    let (mut accepted, mut refused) = (0usize, 0usize);
    for k in 0..cases {
        let seed_k = case_seed(seed, k);
        let mut rng = StdRng::seed_from_u64(seed_k);
        let trial = make(&mut rng);
        clear(&dir);
        for (file, bytes) in &trial.files {
            std::fs::write(dir.join(file), bytes).unwrap();
        }
        let before = listing(&dir);
        let outcome = catch_unwind(AssertUnwindSafe(|| read(&dir, &trial)));
        let problem = match outcome {
            Err(payload) => Some(format!("panicked: {}", panic_message(payload.as_ref()))),
            Ok(Ok(written)) => {
                accepted += 1;
                let mut expected = before.clone();
                expected.extend(written);
                expected.sort();
                let after = listing(&dir);
                (after != expected).then(|| format!("left {after:?}, expected {expected:?}"))
            }
            Ok(Err(err)) => {
                refused += 1;
                let message = err.message();
                let paths: Vec<String> = trial
                    .named
                    .iter()
                    .map(|n| dir.join(n).display().to_string())
                    .collect();
                let names_file = paths.iter().any(|p| {
                    if trial.with_place {
                        message.contains(&format!("{p}:"))
                    } else {
                        message.contains(p.as_str())
                    }
                });
                let names_file = names_file || trial.about_all.iter().any(|m| message.contains(m));
                let after = listing(&dir);
                if message.is_empty() || message.contains(['\n', '\r']) {
                    Some(format!("the error is not one line: {message:?}"))
                } else if !names_file {
                    Some(format!(
                        "the error does not name the file and where: {message}"
                    ))
                } else if after != before {
                    Some(format!(
                        "a refusal left {after:?} (had {before:?}): {message}"
                    ))
                } else {
                    None
                }
            }
        };
        if let Some(problem) = problem {
            let saved =
                std::env::temp_dir().join(format!("elastoss-fuzz-failure-{name}-{seed_k:x}"));
            let _ = std::fs::remove_dir_all(&saved);
            std::fs::create_dir_all(&saved).unwrap();
            for (file, bytes) in &trial.files {
                std::fs::write(saved.join(file), bytes).unwrap();
            }
            failures.push(format!(
                "{name}: case {k}, seed {seed_k:#x} (ELASTOSS_FUZZ_SEED={seed_k:#x} \
                 ELASTOSS_FUZZ_CASES=1 replays it): {problem}; input saved in {}",
                saved.display()
            ));
            if failures.len() == 20 {
                break;
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} failing cases:\n{}",
        failures.len(),
        failures.join("\n")
    );
    eprintln!("fuzz {name}: {accepted} accepted, {refused} refused");
    // Most mutations must break something: a fuzzer whose inputs all pass tests nothing.
    assert!(
        refused * 2 > cases,
        "{name}: only {refused} of {cases} refused"
    );
}

// ---- mutations ----

/// Numbers and number-like tokens that readers get wrong: NaN, infinities, overflow,
/// underflow, negative zero, integers past 2^53 and 2^64, malformed forms.
const WEIRD_NUMBERS: &[&str] = &[
    "NaN",
    "-NaN",
    "nan",
    "inf",
    "-inf",
    "Infinity",
    "-Infinity",
    "1e999",
    "-1e999",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "4.9e-324",
    "1e-400",
    "0",
    "-0",
    "-0.0",
    "-1",
    "1",
    "2",
    "3",
    "1000000",
    "4294967296",
    "9007199254740993",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "1e20",
    "0.5",
    "-0.5",
    "1e-9",
    "123456789012345678901234567890",
    "0x10",
    "1_000",
    "+1",
    ".5",
    "5.",
    "1e",
    "--1",
    "",
];

/// A JSON value of a random kind, as text (some not JSON at all: the weird numbers).
fn random_json(rng: &mut StdRng) -> String {
    match rng.random_range(0..16) {
        0..=5 => WEIRD_NUMBERS[rng.random_range(0..WEIRD_NUMBERS.len())].to_string(),
        6 => "\"text\"".to_string(),
        7 => "\"\"".to_string(),
        8 => ["true", "false", "null"][rng.random_range(0..3)].to_string(),
        9 => ["[]", "{}", "[1,2,3]", "{\"a\":1}", "[null]"][rng.random_range(0..5)].to_string(),
        10 => "\"NaN\"".to_string(),
        11 => format!("\"{}\"", "a".repeat(rng.random_range(100..20_000))),
        12 => {
            let depth = rng.random_range(10..400);
            format!("{}{}", "[".repeat(depth), "]".repeat(depth))
        }
        // Control characters: a message quoting them must stay one line.
        13 => "\"a\\nb\\r\\u0000\\u001b[31m\"".to_string(),
        14 => format!("[{}]", vec!["0.5"; rng.random_range(1..2000)].join(",")),
        _ => format!(
            "{}",
            rng.random::<f64>() * 10f64.powi(rng.random_range(-20..20))
        ),
    }
}

/// Nodes of `v` in preorder: the value and whether its parent is an object (None for the
/// root).
fn nodes(v: &Value) -> Vec<(&Value, Option<bool>)> {
    fn walk<'a>(v: &'a Value, parent: Option<bool>, out: &mut Vec<(&'a Value, Option<bool>)>) {
        out.push((v, parent));
        match v {
            Value::Object(map) => map.values().for_each(|c| walk(c, Some(true), out)),
            Value::Array(items) => items.iter().for_each(|c| walk(c, Some(false), out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, None, &mut out);
    out
}

fn size(v: &Value) -> usize {
    match v {
        Value::Object(map) => 1 + map.values().map(size).sum::<usize>(),
        Value::Array(items) => 1 + items.iter().map(size).sum::<usize>(),
        _ => 1,
    }
}

enum Op {
    /// The node becomes this text.
    Replace(String),
    /// The node is left out of its object or array.
    Remove,
    /// The node appears twice (a repeated key in an object), the second time as this text
    /// or as itself.
    Repeat(Option<String>),
    /// The node's key becomes this one.
    Rename(String),
    /// A member (key, text) or element (text) is added to the node.
    Add(String, String),
}

struct Mutation {
    target: usize,
    op: Op,
}

const NONE: Mutation = Mutation {
    target: usize::MAX,
    op: Op::Remove,
};

fn push_key(out: &mut String, key: &str) {
    out.push_str(&serde_json::to_string(key).unwrap());
    out.push(':');
}

/// Writes `v` as JSON with the mutation `m` applied to the node numbered `m.target` in
/// preorder (`counter` numbers the nodes as they are met).
fn emit(v: &Value, m: &Mutation, counter: &mut usize, out: &mut String) {
    let id = *counter;
    *counter += 1;
    if id == m.target {
        if let Op::Replace(text) = &m.op {
            out.push_str(text);
            *counter += size(v) - 1;
            return;
        }
    }
    let is_object = v.is_object();
    let children: Vec<(Option<&String>, &Value)> = match v {
        Value::Object(map) => map.iter().map(|(k, c)| (Some(k), c)).collect(),
        Value::Array(items) => items.iter().map(|c| (None, c)).collect(),
        leaf => {
            out.push_str(&serde_json::to_string(leaf).unwrap());
            return;
        }
    };
    out.push(if is_object { '{' } else { '[' });
    let mut first = true;
    let mut separator = |out: &mut String| {
        if !first {
            out.push(',');
        }
        first = false;
    };
    for (key, child) in children {
        let hit = *counter == m.target;
        match (&m.op, hit) {
            (Op::Remove, true) => {
                *counter += size(child);
            }
            (Op::Rename(new), true) => {
                separator(out);
                if is_object {
                    push_key(out, new);
                }
                emit(child, &NONE, counter, out);
            }
            (Op::Repeat(second), true) => {
                separator(out);
                if let Some(key) = key {
                    push_key(out, key);
                }
                let mut again = *counter;
                emit(child, &NONE, counter, out);
                separator(out);
                if let Some(key) = key {
                    push_key(out, key);
                }
                match second {
                    Some(text) => out.push_str(text),
                    None => emit(child, &NONE, &mut again, out),
                }
            }
            _ => {
                separator(out);
                if let Some(key) = key {
                    push_key(out, key);
                }
                emit(child, m, counter, out);
            }
        }
    }
    if id == m.target {
        if let Op::Add(key, text) = &m.op {
            separator(out);
            if is_object {
                push_key(out, key);
            }
            out.push_str(text);
        }
    }
    out.push(if is_object { '}' } else { ']' });
}

/// A number near or far from `n`, keeping its kind (integer or not) most of the time.
fn tweak_number(rng: &mut StdRng, n: &serde_json::Number) -> String {
    if let Some(i) = n.as_u64() {
        let options = [
            i.wrapping_add(1),
            i.saturating_sub(1),
            i.wrapping_mul(2),
            0,
            u64::MAX,
            i.wrapping_mul(1_000_000_007),
            1 << 32,
            1 << 53,
        ];
        return options[rng.random_range(0..options.len())].to_string();
    }
    let x = n.as_f64().unwrap_or(0.0);
    let options = [
        -x,
        x * 1e6,
        x / 1e6,
        x * 1e300,
        x * 1e-300,
        0.0,
        x + 1.0,
        x * (1.0 + 1e-12),
        f64::MAX,
        f64::MIN_POSITIVE / 2.0,
    ];
    serde_json::to_string(&options[rng.random_range(0..options.len())]).unwrap()
}

/// Keys that a reader does not know, or nearly knows.
fn weird_key(rng: &mut StdRng) -> String {
    let keys = [
        "unknown",
        "",
        "format ",
        "Format",
        "na\nme",
        "\u{1b}[31m",
        "rod.length_m",
        "levels",
        "shard",
    ];
    keys[rng.random_range(0..keys.len())].to_string()
}

/// One structural mutation of a JSON document.
fn mutate_json(rng: &mut StdRng, v: &Value) -> String {
    let all = nodes(v);
    let target = rng.random_range(0..all.len());
    let (node, parent) = all[target];
    let op = loop {
        let op = match rng.random_range(0..8) {
            0 | 1 => Op::Replace(random_json(rng)),
            2 => match node {
                Value::Number(n) => Op::Replace(tweak_number(rng, n)),
                Value::Array(items) if !items.is_empty() => Op::Replace({
                    // Half or twice the elements.
                    let keep = if rng.random_bool(0.5) {
                        items[..items.len() / 2].to_vec()
                    } else {
                        items.iter().chain(items).cloned().collect()
                    };
                    serde_json::to_string(&keep).unwrap()
                }),
                _ => continue,
            },
            3 if parent.is_some() => Op::Remove,
            4 if parent.is_some() => Op::Repeat(rng.random_bool(0.5).then(|| random_json(rng))),
            5 if parent == Some(true) => Op::Rename(weird_key(rng)),
            6 if node.is_object() || node.is_array() => Op::Add(weird_key(rng), random_json(rng)),
            7 if node.is_object() || node.is_array() => {
                Op::Replace(if node.is_object() { "{}" } else { "[]" }.to_string())
            }
            _ => continue,
        };
        break op;
    };
    let mut out = String::new();
    emit(v, &Mutation { target, op }, &mut 0, &mut out);
    out
}

/// Bytes a mutation inserts: structure characters, digits, control and non-UTF-8 bytes.
fn random_byte(rng: &mut StdRng) -> u8 {
    const INTERESTING: &[u8] = b"\n\r,\"{}[]:-+.eE0159 \t\\";
    match rng.random_range(0..4) {
        0 => rng.random(),
        1 => [0x00, 0xff, 0xc3, 0x80, 0x7f][rng.random_range(0..5)],
        _ => INTERESTING[rng.random_range(0..INTERESTING.len())],
    }
}

/// One to three byte-level mutations: truncation, bit flips, inserted, deleted or repeated
/// bytes.
fn mutate_bytes(rng: &mut StdRng, bytes: &mut Vec<u8>) {
    for _ in 0..rng.random_range(1..=3) {
        let len = bytes.len();
        match rng.random_range(0..6) {
            0 => bytes.truncate(rng.random_range(0..=len)),
            1 if len > 0 => {
                for _ in 0..rng.random_range(1..=8) {
                    let at = rng.random_range(0..len);
                    bytes[at] ^= 1 << rng.random_range(0..8);
                }
            }
            2 => {
                let at = rng.random_range(0..=len);
                let inserted: Vec<u8> = (0..rng.random_range(1..=8))
                    .map(|_| random_byte(rng))
                    .collect();
                bytes.splice(at..at, inserted);
            }
            3 if len > 0 => {
                let at = rng.random_range(0..len);
                let end = (at + rng.random_range(1..=32)).min(len);
                bytes.drain(at..end);
            }
            4 if len > 0 => {
                let at = rng.random_range(0..len);
                let end = (at + rng.random_range(1..=64)).min(len);
                let piece = bytes[at..end].to_vec();
                let to = rng.random_range(0..=len);
                bytes.splice(to..to, piece);
            }
            _ => {
                if len > 0 {
                    let at = rng.random_range(0..len);
                    bytes[at] = random_byte(rng);
                }
            }
        }
    }
}

/// A mutated JSON file: structural mutations (one or two), byte-level ones, or both.
fn mutate_json_file(rng: &mut StdRng, base: &str) -> Vec<u8> {
    let structural = rng.random_range(0..10) >= 3;
    let mut text = base.to_string();
    if structural {
        for _ in 0..rng.random_range(1..=2) {
            match serde_json::from_str::<Value>(&text) {
                Ok(v) => text = mutate_json(rng, &v),
                Err(_) => break,
            }
        }
    }
    let mut bytes = text.into_bytes();
    if !structural || rng.random_bool(0.2) {
        mutate_bytes(rng, &mut bytes);
    }
    bytes
}

/// A weird value for a CSV field.
fn weird_field(rng: &mut StdRng) -> String {
    match rng.random_range(0..6) {
        0..=3 => WEIRD_NUMBERS[rng.random_range(0..WEIRD_NUMBERS.len())].to_string(),
        4 => ["x", " ", "\"0.5\"", "0.5 0.5", "1;2", "\t1"][rng.random_range(0..6)].to_string(),
        _ => "9".repeat(rng.random_range(1..3000)),
    }
}

/// One structural mutation of a CSV file: rows dropped, repeated, swapped or added; columns
/// dropped or repeated in one row or all; fields replaced by weird or nearby numbers; the
/// header renamed; line ends changed.
fn mutate_csv(rng: &mut StdRng, text: &str) -> String {
    let mut lines: Vec<String> = text.split_inclusive('\n').map(str::to_string).collect();
    let n = lines.len();
    if n == 0 {
        return format!("{text}\n");
    }
    let any = |rng: &mut StdRng| rng.random_range(0..n);
    let data = |rng: &mut StdRng| rng.random_range(1.min(n - 1)..n);
    let fields = |line: &str| -> Vec<String> {
        line.trim_end_matches('\n')
            .split(',')
            .map(str::to_string)
            .collect()
    };
    let join = |f: &[String]| format!("{}\n", f.join(","));
    match rng.random_range(0..12) {
        0 => {
            lines.remove(any(rng));
        }
        1 => {
            let k = any(rng);
            let line = lines[k].clone();
            lines.insert(k, line);
        }
        2 => {
            let (a, b) = (any(rng), any(rng));
            lines.swap(a, b);
        }
        3 | 4 => {
            let k = data(rng);
            let mut f = fields(&lines[k]);
            let c = rng.random_range(0..f.len());
            f[c] = weird_field(rng);
            lines[k] = join(&f);
        }
        5 => {
            // A nearby number: still valid, a different throw.
            let k = data(rng);
            let mut f = fields(&lines[k]);
            let c = rng.random_range(0..f.len());
            if let Ok(x) = f[c].parse::<f64>() {
                let options = [-x, x * (1.0 + 1e-15), x * 1e300, x + 1.0, 0.0];
                f[c] = format!("{}", options[rng.random_range(0..options.len())]);
            }
            lines[k] = join(&f);
        }
        6 => {
            let k = data(rng);
            let mut f = fields(&lines[k]);
            let c = rng.random_range(0..f.len());
            if rng.random_bool(0.5) {
                f.remove(c);
            } else {
                let field = f[c].clone();
                f.insert(c, field);
            }
            lines[k] = join(&f);
        }
        7 => {
            // A column dropped or repeated in every line, header included.
            let c = rng.random_range(0..24);
            let drop = rng.random_bool(0.5);
            for line in lines.iter_mut() {
                let mut f = fields(line);
                if c < f.len() {
                    if drop {
                        f.remove(c);
                    } else {
                        let field = f[c].clone();
                        f.insert(c, field);
                    }
                }
                *line = join(&f);
            }
        }
        8 => {
            let mut f = fields(&lines[0]);
            let c = rng.random_range(0..f.len());
            f[c] = ["x", "", "tau_ru_a1", "landing_x "][rng.random_range(0..4)].to_string();
            lines[0] = join(&f);
        }
        9 => match rng.random_range(0..3) {
            0 => {
                let last = lines.last_mut().unwrap();
                last.pop();
            }
            1 => lines.iter_mut().for_each(|l| *l = l.replace('\n', "\r\n")),
            _ => lines.insert(data(rng), "\n".to_string()),
        },
        10 => {
            let line = lines[data(rng)].clone();
            for _ in 0..rng.random_range(1..200) {
                lines.push(line.clone());
            }
        }
        _ => {
            lines.truncate(rng.random_range(0..=n));
        }
    }
    lines.concat()
}

/// A mutated CSV file: structural or byte-level mutations, or both.
fn mutate_csv_file(rng: &mut StdRng, base: &[u8]) -> Vec<u8> {
    let structural = rng.random_range(0..10) >= 3;
    let mut bytes = if structural {
        let mut text = String::from_utf8(base.to_vec()).unwrap();
        for _ in 0..rng.random_range(1..=2) {
            text = mutate_csv(rng, &text);
        }
        text.into_bytes()
    } else {
        base.to_vec()
    };
    if !structural || rng.random_bool(0.2) {
        mutate_bytes(rng, &mut bytes);
    }
    bytes
}

/// `sidecar` with the checksum and row count of `csv`'s rows, so that mutated rows get past
/// the checksum to the checks behind it.
fn fitted_sidecar(sidecar: &[u8], csv: &[u8]) -> Vec<u8> {
    let Ok(mut v) = serde_json::from_slice::<Value>(sidecar) else {
        return sidecar.to_vec();
    };
    let rows = csv
        .iter()
        .position(|&b| b == b'\n')
        .map_or(&[][..], |i| &csv[i + 1..]);
    let mut checksum = Checksum::default();
    checksum.update(rows);
    if let Some(map) = v.as_object_mut() {
        map.insert("checksum".into(), checksum.label().into());
        let count = rows.iter().filter(|&&b| b == b'\n').count();
        map.insert("rows".into(), count.into());
    }
    serde_json::to_vec_pretty(&v).unwrap()
}

// ---- valid inputs ----

/// A small dataset (2 levels: 64 rows), the same grid in 4 shards and in 2, made once.
struct Datasets {
    /// (csv, sidecar) of the whole grid.
    full: (Vec<u8>, Vec<u8>),
    /// Shards k/4.
    quarters: Vec<(Vec<u8>, Vec<u8>)>,
    /// Shards k/2.
    halves: Vec<(Vec<u8>, Vec<u8>)>,
}

fn datasets() -> &'static Datasets {
    static DATASETS: OnceLock<Datasets> = OnceLock::new();
    DATASETS.get_or_init(|| {
        let dir = common::scratch_in_memory("fuzz", "datasets");
        let scenario = Scenario::load(&Path::new(ROOT).join("tests/data/fast.json")).unwrap();
        let make = |name: &str, shard: Option<Shard>| {
            let out = dir.join(name);
            let options = GenerateOptions {
                replace: false,
                out: out.clone(),
                levels: vec![0.5, -0.5],
                shard,
                resume: false,
                threads: 2,
            };
            dataset::generate(&scenario, &options, &AtomicBool::new(false)).unwrap();
            (
                std::fs::read(&out).unwrap(),
                std::fs::read(dataset::sidecar_path(&out)).unwrap(),
            )
        };
        let shards = |count: usize| -> Vec<_> {
            (0..count)
                .map(|index| {
                    make(
                        &format!("s{index}of{count}.csv"),
                        Some(Shard { index, count }),
                    )
                })
                .collect()
        };
        let made = Datasets {
            full: make("full.csv", None),
            quarters: shards(4),
            halves: shards(2),
        };
        let _ = std::fs::remove_dir_all(&dir);
        made
    })
}

fn read_asset(path: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(path)).unwrap()
}

/// `assets/model.json` cut down to 4 hidden units and a few workspace runs (the whole file
/// is 330 kB): the same format, fields and checks, small enough to read 10000 times.
fn small_model() -> String {
    let mut v: Value = serde_json::from_str(&read_asset("assets/model.json")).unwrap();
    cut_layers(&mut v, 4);
    let runs = v["workspace"]["runs"].as_array_mut().unwrap();
    runs.truncate(6);
    let text = serde_json::to_string(&v).unwrap();
    Model::from_json(&text).expect("the cut-down model is valid");
    text
}

/// `assets/inverse.json` cut down to 4 hidden units.
fn small_inverse() -> String {
    let mut v: Value = serde_json::from_str(&read_asset("assets/inverse.json")).unwrap();
    cut_layers(&mut v, 4);
    let text = serde_json::to_string(&v).unwrap();
    InverseModel::from_json(&text).expect("the cut-down inverse is valid");
    text
}

/// Keeps the first `units` hidden units of a network file's two layers.
fn cut_layers(v: &mut Value, units: usize) {
    let layers = v["layers"].as_array_mut().unwrap();
    let hidden = &mut layers[0];
    hidden["weights"].as_array_mut().unwrap().truncate(units);
    hidden["bias"].as_array_mut().unwrap().truncate(units);
    let output = &mut layers[1];
    for row in output["weights"].as_array_mut().unwrap() {
        row.as_array_mut().unwrap().truncate(units);
    }
    if let Some(training) = v.get_mut("training").and_then(Value::as_object_mut) {
        training.insert("units".into(), units.into());
        training.remove("members");
    }
}

// ---- the readers ----

#[test]
fn scenario_files() {
    let bases = [
        read_asset("assets/scenarios/paper.json"),
        read_asset("tests/data/fast.json"),
        read_asset("tests/data/paper.json"),
    ];
    for base in &bases {
        Scenario::from_json(base, "base").unwrap();
    }
    fuzz(
        "scenario",
        0x5ce0_a210,
        |rng| {
            let base = &bases[rng.random_range(0..bases.len())];
            Trial {
                files: vec![("scenario.json".into(), mutate_json_file(rng, base))],
                named: vec!["scenario.json".into()],
                with_place: true,
                about_all: &[],
            }
        },
        |dir, _| Scenario::load(&dir.join("scenario.json")).map(|_| vec![]),
    );
}

#[test]
fn dataset_files_and_sidecars() {
    let data = datasets();
    fuzz(
        "dataset",
        0x0da7_a5e7,
        |rng| {
            let (csv, sidecar) = if rng.random_bool(0.5) {
                &data.full
            } else {
                &data.quarters[rng.random_range(0..4)]
            };
            let (csv, sidecar) = match rng.random_range(0..5) {
                // Rows mutated: beside their sidecar, a sidecar fitted to them, or alone.
                0 => (mutate_csv_file(rng, csv), Some(sidecar.clone())),
                1 => {
                    let mutated = mutate_csv_file(rng, csv);
                    let fitted = fitted_sidecar(sidecar, &mutated);
                    (mutated, Some(fitted))
                }
                2 => (mutate_csv_file(rng, csv), None),
                // The sidecar mutated, or both.
                3 => {
                    let text = std::str::from_utf8(sidecar).unwrap();
                    (csv.clone(), Some(mutate_json_file(rng, text)))
                }
                _ => {
                    let text = std::str::from_utf8(sidecar).unwrap();
                    (mutate_csv_file(rng, csv), Some(mutate_json_file(rng, text)))
                }
            };
            let mut files = vec![("d.csv".to_string(), csv)];
            files.extend(sidecar.map(|s| ("d.csv.json".to_string(), s)));
            Trial {
                files,
                named: vec!["d.csv".into(), "d.csv.json".into()],
                with_place: true,
                about_all: &[],
            }
        },
        |dir, _| Dataset::load(&dir.join("d.csv")).map(|_| vec![]),
    );
}

#[test]
fn shard_sets() {
    let data = datasets();
    fuzz(
        "merge",
        0x5a4d_5e75,
        |rng| {
            // The four quarters, sometimes a half or the whole grid among them.
            let mut files: Vec<(String, Vec<u8>)> = Vec::new();
            let mut given: Vec<String> = Vec::new();
            let mut add = |name: String, (csv, sidecar): &(Vec<u8>, Vec<u8>)| {
                files.push((name.clone(), csv.clone()));
                files.push((format!("{name}.json"), sidecar.clone()));
                name
            };
            for k in 0..4 {
                given.push(add(format!("q{k}.csv"), &data.quarters[k]));
            }
            let set_changed = rng.random_bool(0.5);
            if set_changed {
                match rng.random_range(0..5) {
                    0 => {
                        given.remove(rng.random_range(0..4));
                    }
                    1 => {
                        let k = rng.random_range(0..4);
                        given.insert(rng.random_range(0..4), given[k].clone());
                    }
                    2 => {
                        let extra = add("full.csv".into(), &data.full);
                        given.insert(rng.random_range(0..=4), extra);
                    }
                    3 => {
                        let k = rng.random_range(0..2);
                        given[rng.random_range(0..4)] = add(format!("h{k}.csv"), &data.halves[k]);
                    }
                    _ => given.shuffle(rng),
                }
            }
            let file_changed = !set_changed || rng.random_bool(0.5);
            if file_changed {
                // One shard's rows or sidecar.
                let k = rng.random_range(0..4);
                let (csv, sidecar) = &data.quarters[k];
                let name = format!("q{k}.csv");
                match rng.random_range(0..4) {
                    0 => files[2 * k].1 = mutate_csv_file(rng, csv),
                    1 => {
                        let mutated = mutate_csv_file(rng, csv);
                        files[2 * k + 1].1 = fitted_sidecar(sidecar, &mutated);
                        files[2 * k].1 = mutated;
                    }
                    2 => {
                        files.retain(|(n, _)| *n != format!("{name}.json"));
                    }
                    _ => {
                        let text = std::str::from_utf8(sidecar).unwrap();
                        files[2 * k + 1].1 = mutate_json_file(rng, text);
                    }
                }
            }
            let mut named = given.clone();
            named.push("m.csv".into());
            // The list of shards given travels in an extra "file" the reader does not see.
            files.push(("given".into(), given.join("\n").into_bytes()));
            Trial {
                files,
                named,
                with_place: false,
                about_all: &["is missing (only"],
            }
        },
        |dir, trial| {
            let given = &trial.files.last().unwrap().1;
            let shards: Vec<PathBuf> = std::str::from_utf8(given)
                .unwrap()
                .lines()
                .map(|n| dir.join(n))
                .collect();
            let out = dir.join("m.csv");
            let rows = dataset::merge(&out, &shards)?;
            // What a merge accepts must read back.
            let merged = Dataset::load(&out)
                .unwrap_or_else(|e| panic!("the merged dataset does not read back: {e}"));
            assert_eq!(merged.rows.len(), rows);
            Ok(vec!["m.csv".into(), "m.csv.json".into()])
        },
    );
}

#[test]
fn model_files() {
    let model = small_model();
    let inverse = small_inverse();
    fuzz(
        "model",
        0x30de_1f11,
        |rng| {
            // Now and then an inverse model: the wrong direction.
            let base = if rng.random_range(0..20) == 0 {
                &inverse
            } else {
                &model
            };
            Trial {
                files: vec![("m.json".into(), mutate_json_file(rng, base))],
                named: vec!["m.json".into()],
                with_place: true,
                about_all: &[],
            }
        },
        |dir, _| Model::load(&dir.join("m.json")).map(|_| vec![]),
    );
}

#[test]
fn inverse_model_files() {
    let model = small_model();
    let inverse = small_inverse();
    fuzz(
        "inverse",
        0x1a5e_f11e,
        |rng| {
            let base = if rng.random_range(0..20) == 0 {
                &model
            } else {
                &inverse
            };
            Trial {
                files: vec![("i.json".into(), mutate_json_file(rng, base))],
                named: vec!["i.json".into()],
                with_place: true,
                about_all: &[],
            }
        },
        |dir, _| InverseModel::load(&dir.join("i.json")).map(|_| vec![]),
    );
}
