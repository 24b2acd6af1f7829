//! wasm32 entry points for `run.mjs`: load a model with its card, replay its golden vectors, run it.
//! The timing loop is in JavaScript (`performance.now`), which wasm32-unknown-unknown lacks.

#[path = "../../../src/guard.rs"]
mod guard;

#[path = "../../../src/nn/mod.rs"]
#[allow(dead_code, unused_imports)]
mod nn;

use nn::{Backend, GoldenCase, Model, ModelCard, Tensor, parse_golden};
use wasm_bindgen::prelude::*;

#[wasm_bindgen]
pub struct Bench {
    model: Model,
    case: GoldenCase,
}

fn js(e: impl std::fmt::Display) -> JsValue {
    JsValue::from_str(&e.to_string())
}

#[wasm_bindgen]
impl Bench {
    /// Loads on the built-in interpreter (the wasm backend), checking the card as the app does.
    #[wasm_bindgen(constructor)]
    pub fn new(onnx: &[u8], card_json: &str, golden_json: &str) -> Result<Bench, JsValue> {
        let card = ModelCard::from_json(card_json, "card").map_err(js)?;
        let model = Model::load(onnx, card, Backend::Builtin).map_err(js)?;
        let case =
            parse_golden(golden_json, "golden").map_err(js)?.into_iter().next().ok_or_else(|| js("no golden case"))?;
        Ok(Bench { model, case })
    }

    /// Runs once on the golden inputs.
    pub fn run(&self) -> Result<(), JsValue> {
        self.model.run(&self.case.run_inputs()).map(|_| ()).map_err(js)
    }

    /// Largest error against the golden outputs, relative to max(1, |output|) as in tests/nn.rs.
    pub fn golden_error(&self) -> Result<f32, JsValue> {
        let outputs = self.model.run(&self.case.run_inputs()).map_err(js)?;
        let mut worst = 0.0f32;
        for (spec, got) in self.model.card().outputs.iter().zip(&outputs) {
            let Some((_, want)) = self.case.outputs.iter().find(|(n, _)| *n == spec.name) else { continue };
            let scale = want.data.iter().fold(1.0f32, |m, v| m.max(v.abs()));
            let d =
                Tensor::max_abs_diff(got, want).ok_or_else(|| js(format!("`{}`: shape {:?}", spec.name, got.shape)))?;
            worst = worst.max(d / scale);
        }
        Ok(worst)
    }

    pub fn batch(&self) -> String {
        self.model.card().inputs.first().and_then(|s| s.shape.first()).map_or("?".to_owned(), |d| d.to_string())
    }
}
