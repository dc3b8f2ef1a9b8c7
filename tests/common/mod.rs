//! Synthetic data and models shared by the tests and the bench.
#![allow(dead_code)]

use elastoss::model::{
    Activation, Dense, Metrics, Model, Network, Normalization, NormalizationKind, TrainedOn,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};

/// A fresh scratch folder `elastoss-<what>-<pid>-<name>` in /dev/shm where there is one (the
/// kill and fuzz tests write many small files), else in the temporary folder.
pub fn scratch_in_memory(what: &str, name: &str) -> PathBuf {
    let shm = Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let dir = base.join(format!("elastoss-{what}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The number in environment variable `name` (decimal, or hex after `0x`), if set; a value
/// that is not a number fails the test.
pub fn env_number(name: &str) -> Option<u64> {
    let text = std::env::var(name).ok()?;
    let text = text.trim();
    let parsed = match text.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => text.parse(),
    };
    Some(parsed.unwrap_or_else(|_| panic!("{name}: '{text}' is not a number")))
}

/// The names in `dir`, sorted.
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The paper's grid levels.
pub const LEVELS: [f64; 6] = [0.5, 0.3, 0.1, -0.1, -0.3, -0.5];

/// A smooth, coupled, nonlinear "landing" of the six forward values, a few metres across,
/// z constant (the ground). The same function as scripts/make_synthetic_csv.py.
pub fn synthetic_landing(t: &[f64; 6]) -> [f64; 3] {
    let [a1, a2, a3, b1, b2, b3] = *t;
    let p = 1.6 * a1 + 1.1 * a2 + 0.6 * a3;
    let q = 1.6 * b1 + 1.1 * b2 + 0.6 * b3;
    let r = p.hypot(q);
    let mut g = if r > 1e-12 {
        2.4 * (0.9 * r).tanh() / r
    } else {
        2.4 * 0.9
    };
    g *= 1.0 + 0.1 * (3.0 * (a2 - b2)).sin();
    let ang = 0.3 * (a3 * b1 - b3 * a1) + 0.2 * a2 * b2;
    let (s, c) = ang.sin_cos();
    [
        g * (c * p - s * q) + 0.05 * a1 * b2,
        g * (s * p + c * q) + 0.05 * a2 * b3,
        -1.5,
    ]
}

/// The 12 inputs (-tau, tau) of a forward actuation.
pub fn input_of(tau: &[f64; 6]) -> [f64; 12] {
    std::array::from_fn(|i| if i < 6 { -tau[i] } else { tau[i - 6] })
}

/// The full grid over `levels` (lexicographic, like the dataset), with synthetic landings.
pub fn grid(levels: &[f64]) -> (Vec<[f64; 12]>, Vec<[f64; 3]>) {
    let k = levels.len();
    let n = k.pow(6);
    let mut inputs = Vec::with_capacity(n);
    let mut targets = Vec::with_capacity(n);
    for idx in 0..n {
        let mut rest = idx;
        let mut tau = [0.0; 6];
        for j in (0..6).rev() {
            tau[j] = levels[rest % k];
            rest /= k;
        }
        inputs.push(input_of(&tau));
        targets.push(synthetic_landing(&tau));
    }
    (inputs, targets)
}

/// `n` random actuation sets in [-0.5, 0.5]^6 with synthetic landings.
pub fn random_rows(n: usize, seed: u64) -> (Vec<[f64; 12]>, Vec<[f64; 3]>) {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let tau: [f64; 6] = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
            (input_of(&tau), synthetic_landing(&tau))
        })
        .unzip()
}

/// A model with random weights and non-trivial normalisations, ready to save.
pub fn random_model(units: usize, activation: Activation, seed: u64) -> Model {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
    let dense = |inputs: usize, outputs: usize, r: &mut dyn FnMut(f64, f64) -> f64| {
        let mut d = Dense::zeros(inputs, outputs);
        d.weights.iter_mut().for_each(|w| *w = r(-0.7, 0.7));
        d.bias.iter_mut().for_each(|b| *b = r(-0.3, 0.3));
        d
    };
    let hidden = dense(12, units, &mut r);
    let output = dense(units, 3, &mut r);
    Model::new(Network {
        activation,
        input_normalization: Normalization {
            kind: NormalizationKind::Zscore,
            shift: (0..12).map(|_| r(-0.1, 0.1)).collect(),
            scale: (0..12).map(|_| r(0.2, 0.4)).collect(),
        },
        output_normalization: Normalization {
            kind: NormalizationKind::Zscore,
            shift: vec![r(-0.5, 0.5), r(-0.5, 0.5), -1.5],
            scale: vec![r(0.8, 1.2), r(0.8, 1.2), 1.0],
        },
        hidden,
        output,
        trained_on: Some(TrainedOn {
            data: "synthetic.csv".into(),
            checksum: "none".into(),
            ..TrainedOn::default()
        }),
        metrics: Some(Metrics {
            test_mean_mm: 1.25,
            test_max_mm: 10.5,
        }),
        training: None,
    })
}
