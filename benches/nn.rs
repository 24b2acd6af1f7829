//! Latency of every network in `models/` (and the fixtures) on each native backend.
//!
//! `cargo bench --bench nn`. Each model runs at the batch its card fixes (a `*_b16` export gives the
//! batch-16 figure); inputs are the golden ones when present, else zeros. Benchmark ids read
//! `<dir>/<model>/b<batch>/<backend>`. `SCENEWALK_BENCH_MODELS=DIR` adds a folder of other exports
//! (`python -m scenewalk_training export mapper --batch 1 --out DIR` for the batch sizes models/ does
//! not keep). The wasm32 figures come from `tools/nn-wasm-bench`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use scenewalk::nn::{Backend, Dim, Model, ModelCard, Tensor, parse_golden};

fn cards(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut out: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(".json") && !n.ends_with(".golden.json"))
        })
        .collect();
    out.sort();
    out
}

fn inputs(card: &ModelCard, golden: &Path) -> Vec<(String, Tensor)> {
    if let Ok(text) = std::fs::read_to_string(golden)
        && let Ok(cases) = parse_golden(&text, &golden.display().to_string())
        && let Some(case) = cases.into_iter().next()
    {
        return case.inputs;
    }
    let fixed =
        |s: &scenewalk::nn::TensorSpec| s.shape.iter().map(|d| if let Dim::Fixed(n) = d { *n } else { 1 }).collect();
    card.inputs.iter().map(|s| (s.name.clone(), Tensor::zeros(fixed(s)))).collect()
}

fn bench_models(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("nn");
    group.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    let mut dirs = vec![("models", root.join("models")), ("fixtures", root.join("tests/fixtures/nn"))];
    if let Some(extra) = std::env::var_os("SCENEWALK_BENCH_MODELS") {
        dirs.push(("extra", PathBuf::from(extra)));
    }
    for (label, dir) in dirs {
        for card_path in cards(&dir) {
            let Ok(text) = std::fs::read_to_string(&card_path) else { continue };
            let Ok(card) = ModelCard::from_json(&text, &card_path.display().to_string()) else { continue };
            let Ok(onnx) = std::fs::read(dir.join(card.onnx_file())) else { continue };
            let batch = card.inputs.first().and_then(|s| s.shape.first()).map_or("?".to_owned(), Dim::to_string);
            let data = inputs(&card, &dir.join(format!("{}.golden.json", card.name)));
            let run_inputs: Vec<(&str, Tensor)> = data.iter().map(|(n, t)| (n.as_str(), t.clone())).collect();
            for backend in Backend::available() {
                let model = match Model::load(&onnx, card.clone(), backend) {
                    Ok(m) => m,
                    Err(e) => {
                        eprintln!("skip {}: {e}", card.name);
                        continue;
                    }
                };
                if let Err(e) = model.run(&run_inputs) {
                    eprintln!("skip {} on {}: {e}", card.name, backend.name());
                    continue;
                }
                let id = format!("{label}/{}/b{batch}/{}", card.name, backend.id());
                group.bench_function(id, |b| b.iter(|| model.run(&run_inputs)));
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench_models);
criterion_main!(benches);
