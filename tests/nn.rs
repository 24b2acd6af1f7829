//! nn/: golden vectors replayed on every runtime, card mismatches refused, bad files are errors.
//!
//! Every `<name>.json` card with a `<name>.golden.json` beside it, in `models/` (the trained networks,
//! once exported) and `tests/fixtures/nn/` (tiny networks from `make_fixtures.py`), is replayed on
//! the built-in interpreter and, when its library loads, ONNX Runtime.

use std::path::{Path, PathBuf};

use scenewalk::nn::{Backend, Dim, Model, ModelCard, NnError, Tensor, ort_backend, parse_golden};

/// Absolute error allowed where the golden file states none, scaled up for outputs larger than 1 (raw,
/// de-normalised features). A file with compressed weights states its own (`tolerance`: what its
/// int8 / float16 weights cost against the float32 PyTorch outputs, training/.../compress.py).
const TOL: f32 = 1e-4;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixtures() -> PathBuf {
    root().join("tests/fixtures/nn")
}

/// (card path, golden path) for every card with golden vectors in `dir`.
fn golden_cards(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut out: Vec<_> = entries
        .flatten()
        .filter_map(|e| {
            let path = e.path();
            let name = path.file_name()?.to_str()?;
            let stem = name.strip_suffix(".json").filter(|s| !s.ends_with(".golden"))?;
            let golden = dir.join(format!("{stem}.golden.json"));
            golden.is_file().then_some((path, golden))
        })
        .collect();
    out.sort();
    out
}

fn read_card(path: &Path) -> ModelCard {
    let text = std::fs::read_to_string(path).unwrap();
    ModelCard::from_json(&text, &path.display().to_string()).unwrap()
}

/// Replays every golden case of every card on `backend`; returns how many models ran.
fn replay_all(backend: Backend) -> usize {
    let mut failures = Vec::new();
    let mut models = 0;
    for dir in [root().join("models"), fixtures()] {
        for (card_path, golden_path) in golden_cards(&dir) {
            let card = read_card(&card_path);
            let label = format!("{} on {}", card_path.display(), backend.name());
            let onnx = std::fs::read(dir.join(card.onnx_file())).unwrap();
            let model = match Model::load(&onnx, card, backend) {
                Ok(m) => m,
                Err(e) => {
                    failures.push(format!("{label}: load: {e}"));
                    continue;
                }
            };
            let golden_text = std::fs::read_to_string(&golden_path).unwrap();
            let cases = parse_golden(&golden_text, &golden_path.display().to_string()).unwrap();
            let tol = serde_json::from_str::<serde_json::Value>(&golden_text).unwrap()["tolerance"]
                .as_f64()
                .map_or(TOL, |t| t as f32);
            assert!(!cases.is_empty(), "{}: no cases", golden_path.display());
            let mut worst = 0.0f32;
            for (ci, case) in cases.iter().enumerate() {
                let outputs = match model.run(&case.run_inputs()) {
                    Ok(o) => o,
                    Err(e) => {
                        failures.push(format!("{label}: case {ci}: run: {e}"));
                        continue;
                    }
                };
                for (spec, got) in model.card().outputs.iter().zip(&outputs) {
                    let Some((_, want)) = case.outputs.iter().find(|(n, _)| *n == spec.name) else {
                        continue; // golden files may leave an output out
                    };
                    let scale = want.data.iter().fold(1.0f32, |m, v| m.max(v.abs()));
                    match got.max_abs_diff(want) {
                        Some(d) if d <= tol * scale => worst = worst.max(d / scale),
                        Some(d) => failures.push(format!(
                            "{label}: case {ci}: `{}` differs by {d:e} (> {tol:e} x {scale})",
                            spec.name
                        )),
                        None => failures.push(format!(
                            "{label}: case {ci}: `{}` shape {:?}, golden {:?}",
                            spec.name, got.shape, want.shape
                        )),
                    }
                }
            }
            eprintln!(
                "{label}: {} case(s) replayed, worst error {worst:.1e} (relative to max(1, |output|), tolerance {tol:.0e})",
                cases.len()
            );
            models += 1;
        }
    }
    assert!(failures.is_empty(), "golden replay failed:\n{}", failures.join("\n"));
    models
}

fn ort_or_skip() -> bool {
    if ort_backend::is_available() {
        eprintln!("ONNX Runtime from {}", ort_backend::dylib_path().unwrap().display());
        true
    } else {
        eprintln!("SKIP ONNX Runtime: {}", ort_backend::unavailable_reason().unwrap_or_default());
        false
    }
}

#[test]
fn golden_replay_builtin() {
    assert!(replay_all(Backend::Builtin) >= 3, "expected at least the three fixtures");
}

#[test]
fn golden_replay_ort() {
    if ort_or_skip() {
        assert!(replay_all(Backend::Ort) >= 3, "expected at least the three fixtures");
    }
}

fn backends() -> Vec<Backend> {
    let b = Backend::available();
    if !b.contains(&Backend::Ort) {
        ort_or_skip();
    }
    b
}

fn fixture(name: &str) -> (Vec<u8>, ModelCard) {
    let card = read_card(&fixtures().join(format!("{name}.json")));
    (std::fs::read(fixtures().join(card.onnx_file())).unwrap(), card)
}

fn load_err(onnx: &[u8], card: ModelCard, backend: Backend) -> NnError {
    match Model::load(onnx, card, backend) {
        Ok(_) => panic!("{}: a mismatching card was accepted", backend.name()),
        Err(e) => e,
    }
}

#[test]
fn wrong_input_name_is_refused() {
    for backend in backends() {
        let (onnx, mut card) = fixture("tiny_mlp");
        card.inputs[1].name = "action".into();
        let e = load_err(&onnx, card, backend);
        let msg = e.to_string();
        assert!(matches!(e, NnError::TensorNames { kind: "input", .. }), "{msg}");
        assert!(msg.contains("tiny_mlp.onnx") && msg.contains("[z, action]") && msg.contains("[z, cond]"), "{msg}");
    }
}

#[test]
fn wrong_output_name_is_refused() {
    for backend in backends() {
        let (onnx, mut card) = fixture("tiny_mlp");
        card.outputs.pop();
        let msg = load_err(&onnx, card, backend).to_string();
        assert!(msg.contains("output") && msg.contains("card has [y], file has [y, aux]"), "{msg}");
    }
}

#[test]
fn wrong_shape_is_refused() {
    for backend in backends() {
        let (onnx, mut card) = fixture("tiny_encoder");
        card.inputs[0].shape[1] = Dim::Fixed(12);
        let msg = load_err(&onnx, card.clone(), backend).to_string();
        assert!(msg.contains("input `x` has shape [1, 10, 16], the model card says [1, 12, 16]"), "{msg}");

        card.inputs[0].shape[1] = Dim::Fixed(10);
        card.outputs[0].shape.pop();
        let msg = load_err(&onnx, card.clone(), backend).to_string();
        assert!(msg.contains("output `y` has shape [1, 10, 16], the model card says [1, 10]"), "{msg}");

        // A card promising a free batch axis the file does not have.
        card.outputs[0].shape.push(Dim::Fixed(16));
        card.inputs[0].shape[0] = Dim::Symbol("batch".into());
        let msg = load_err(&onnx, card, backend).to_string();
        assert!(msg.contains("[batch, 10, 16]"), "{msg}");
    }
}

#[test]
fn wrong_dtype_is_refused() {
    for backend in backends() {
        let (onnx, mut card) = fixture("tiny_mlp");
        card.inputs[0].dtype = "int64".into();
        let msg = load_err(&onnx, card, backend).to_string();
        assert!(msg.contains("input `z` is float32, the model card says int64"), "{msg}");
    }
}

#[test]
fn wrong_sha256_is_refused() {
    let (onnx, mut card) = fixture("tiny_mlp");
    card.sha256 = Some("00".repeat(32));
    let e = load_err(&onnx, card, Backend::Builtin);
    assert!(matches!(e, NnError::Sha256 { .. }), "{e}");
    assert!(e.to_string().contains("tiny_mlp.onnx: sha256 is "), "{e}");
}

#[test]
fn corrupt_onnx_is_an_error() {
    for backend in backends() {
        let (onnx, mut card) = fixture("tiny_encoder");
        card.sha256 = None;
        let garbage: Vec<u8> = (0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
        for bytes in [&onnx[..onnx.len() / 2], &onnx[..0], &garbage[..], b"not an onnx file"] {
            let e = load_err(bytes, card.clone(), backend);
            assert!(matches!(e, NnError::Onnx { .. }), "{}: {e}", backend.name());
            assert!(e.to_string().contains("tiny_encoder.onnx"), "{e}");
        }
    }
}

#[test]
fn bad_inputs_are_errors() {
    for backend in backends() {
        let (onnx, card) = fixture("tiny_mlp");
        let model = Model::load(&onnx, card, backend).unwrap();
        let z = Tensor::zeros(vec![1, 8]);
        let cond = Tensor::zeros(vec![1, 4]);
        let cases: Vec<(Vec<(&str, Tensor)>, &str)> = vec![
            (vec![("z", z.clone())], "missing input `cond`"),
            (vec![("z", z.clone()), ("cond", cond.clone()), ("x", cond.clone())], "unknown input `x`"),
            (
                vec![("z", z.clone()), ("cond", Tensor::zeros(vec![2, 4]))],
                "`cond` has shape [2, 4], the card says [1, 4]",
            ),
            (vec![("z", z.clone()), ("cond", cond.clone()), ("cond", cond.clone())], "given twice"),
            (
                vec![("z", Tensor { shape: vec![1, 8], data: vec![0.0; 7] }), ("cond", cond.clone())],
                "needs 8 values, got 7",
            ),
        ];
        for (inputs, want) in cases {
            let msg = model.run(&inputs).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(msg.contains(want), "{}: `{msg}` lacks `{want}`", backend.name());
        }
        // Inputs in any order; outputs in card order.
        let out = model.run(&[("cond", cond), ("z", z)]).unwrap();
        assert_eq!(out.iter().map(|t| t.shape.clone()).collect::<Vec<_>>(), vec![vec![1, 6], vec![1, 1]]);
    }
}

#[test]
fn backends_agree() {
    if !ort_or_skip() {
        return;
    }
    let (onnx, card) = fixture("tiny_encoder");
    let builtin = Model::load(&onnx, card.clone(), Backend::Builtin).unwrap();
    let ort = Model::load(&onnx, card, Backend::Ort).unwrap();
    let x = Tensor::new(vec![1, 10, 16], (0..160).map(|i| (i as f32 * 0.37).sin()).collect()).unwrap();
    let a = builtin.run(&[("x", x.clone())]).unwrap();
    let b = ort.run(&[("x", x)]).unwrap();
    assert!(a[0].max_abs_diff(&b[0]).unwrap() < 1e-5);
    assert_eq!(Backend::default_native(), Backend::Ort);
}

#[test]
fn models_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Model>();
}

#[test]
fn from_dir_and_from_bytes() {
    let model = Model::from_dir(&fixtures(), "tiny_mlp_b16", Backend::Builtin).unwrap();
    assert_eq!(model.card().inputs[0].shape, vec![Dim::Fixed(16), Dim::Fixed(8)]);
    let e = Model::from_dir(&fixtures(), "no_such_model", Backend::Builtin).err().unwrap();
    assert!(e.to_string().contains("no_such_model.json"), "{e}");
    // The web's path: the same files as bytes.
    let dir = fixtures();
    let card = std::fs::read_to_string(dir.join("tiny_mlp_b16.json")).unwrap();
    let onnx = std::fs::read(dir.join(model.card().onnx_file())).unwrap();
    let fetched = Model::from_bytes(&onnx, &card, "tiny_mlp_b16.json", Backend::Builtin).unwrap();
    assert_eq!(fetched.card().inputs, model.card().inputs);
    let e = Model::from_bytes(&onnx[..onnx.len() / 2], &card, "tiny_mlp_b16.json", Backend::Builtin).err().unwrap();
    assert!(e.to_string().contains("tiny_mlp_b16"), "{e}");
}

#[test]
fn golden_layouts_parse() {
    let flat = r#"{"inputs": {"a": {"shape": [2, 2], "data": [1, 2, 3, 4]}}, "outputs": {"b": [[1.5], [2.5]]}}"#;
    let cases = parse_golden(flat, "flat").unwrap();
    assert_eq!(cases[0].inputs[0].1, Tensor::new(vec![2, 2], vec![1.0, 2.0, 3.0, 4.0]).unwrap());
    assert_eq!(cases[0].outputs[0].1.shape, vec![2, 1]);
    let list = format!("[{flat}, {flat}]");
    assert_eq!(parse_golden(&list, "list").unwrap().len(), 2);
    let bad = r#"{"inputs": {"a": {"shape": [3], "data": [1, 2]}}, "outputs": {}}"#;
    assert!(parse_golden(bad, "bad").is_err());
    assert!(parse_golden("nonsense", "bad").is_err());
}
