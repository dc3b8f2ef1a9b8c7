//! The README's sample outputs come from the current build: every ```text block that starts
//! with `$ elastoss ...` is run, and its output must match the block (wall-clock times, in ms,
//! are masked: they vary from run to run). `UPDATE_README=1 cargo test --release --test readme`
//! rewrites the blocks from the current build instead.

use std::process::Command;

const README: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");

/// One sample: the block's line range in the README, its command line, its output lines.
struct Sample {
    first_line: usize,
    end_line: usize,
    args: Vec<String>,
    shown: Vec<String>,
}

fn samples(text: &str) -> Vec<Sample> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    let mut k = 0;
    while k < lines.len() {
        if lines[k].trim_end() == "```text" {
            if let Some(command) = lines.get(k + 1).and_then(|l| l.strip_prefix("$ elastoss ")) {
                let end = (k + 2..lines.len())
                    .find(|&j| lines[j].trim_end() == "```")
                    .expect("a closed block");
                found.push(Sample {
                    first_line: k + 2,
                    end_line: end,
                    args: split_args(command),
                    shown: lines[k + 2..end].iter().map(|l| l.to_string()).collect(),
                });
                k = end;
            }
        }
        k += 1;
    }
    found
}

/// Splits a shell-like command line on spaces, keeping "double-quoted" words whole.
fn split_args(line: &str) -> Vec<String> {
    let mut args = Vec::new();
    let mut word = String::new();
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ' ' if !quoted => {
                if !word.is_empty() {
                    args.push(std::mem::take(&mut word));
                }
            }
            _ => word.push(c),
        }
    }
    if !word.is_empty() {
        args.push(word);
    }
    args
}

/// The line with every number that is followed by " ms" (a wall-clock time) replaced by `#`.
fn mask_times(line: &str) -> String {
    let mut out = String::new();
    let chars: Vec<char> = line.chars().collect();
    let mut k = 0;
    while k < chars.len() {
        if chars[k].is_ascii_digit() {
            let start = k;
            while k < chars.len() && (chars[k].is_ascii_digit() || chars[k] == '.') {
                k += 1;
            }
            let rest: String = chars[k..].iter().collect();
            // Wall-clock times are in ms; seconds in the samples are simulated, exact.
            let timed = rest.starts_with(" ms");
            if timed {
                out.push('#');
            } else {
                out.extend(&chars[start..k]);
            }
            continue;
        }
        out.push(chars[k]);
        k += 1;
    }
    out
}

/// What the command prints: stdout, or for a sample of a refusal (one line starting with
/// "elastoss: ") its line on stderr, with the exit status it must have.
fn run(args: &[String], refusal: bool) -> Vec<String> {
    let output = Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    assert_eq!(
        output.status.success(),
        !refusal,
        "elastoss {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&output.stderr)
    );
    let text = if refusal {
        &output.stderr
    } else {
        &output.stdout
    };
    String::from_utf8_lossy(text)
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn the_readme_samples_are_what_the_build_prints() {
    let text = std::fs::read_to_string(README).unwrap();
    let samples = samples(&text);
    assert!(samples.len() >= 2, "the README shows its sample outputs");
    let update = std::env::var_os("UPDATE_README").is_some();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut drifted = Vec::new();
    // From the last block up, so that earlier line numbers stay valid while rewriting.
    for sample in samples.iter().rev() {
        // A refusal is one line on stderr (the help's first line also starts "elastoss: ").
        let refusal = sample.shown.len() == 1 && sample.shown[0].starts_with("elastoss: ");
        let printed = run(&sample.args, refusal);
        let masked = |v: &[String]| v.iter().map(|l| mask_times(l)).collect::<Vec<_>>();
        if masked(&printed) != masked(&sample.shown) {
            drifted.push(format!(
                "$ elastoss {}\n  README:\n    {}\n  build:\n    {}",
                sample.args.join(" "),
                sample.shown.join("\n    "),
                printed.join("\n    ")
            ));
            lines.splice(sample.first_line..sample.end_line, printed);
        }
    }
    if update {
        let mut new = lines.join("\n");
        new.push('\n');
        std::fs::write(README, new).unwrap();
        return;
    }
    assert!(
        drifted.is_empty(),
        "the README's samples drifted from the build (UPDATE_README=1 rewrites them):\n{}",
        drifted.join("\n")
    );
}

#[test]
fn times_are_masked_and_other_numbers_kept() {
    assert_eq!(
        mask_times("tau (0.0472, -0.0066)  found in 0.26 ms"),
        "tau (0.0472, -0.0066)  found in # ms"
    );
    assert_eq!(
        mask_times("release at 0.1050 s (0.12, 3) m"),
        "release at 0.1050 s (0.12, 3) m"
    );
    assert_eq!(
        mask_times("error 0.607 mm (0.0478 % of d)"),
        "error 0.607 mm (0.0478 % of d)"
    );
    assert_eq!(
        split_args(r#"video --targets "0.6,0.45;-0.5,0.8" --out v.mp4"#),
        ["video", "--targets", "0.6,0.45;-0.5,0.8", "--out", "v.mp4"]
    );
}
