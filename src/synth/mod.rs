//! The paper's pipeline, one public function per stage and file: [`anchor::place`],
//! [`mapper::neural_map`], [`path::route`], [`motion::piece`], [`refine::refine`] (with [`soles::lift_soles`] and [`hands::hands_out`]); [`program`]
//! sequences them for one character and [`take`] for several (re-plan, wait, metrics). [`steps`] is
//! the action program, [`networks`] the trained decoders, [`samples`] the networks on their own.

pub mod anchor;
pub mod context;
pub mod crowd;
pub mod duck;
pub mod export;
pub mod hands;
pub mod lbfgs;
pub mod limbs;
pub mod mapper;
pub mod matching;
pub mod matching_apd;
pub mod motion;
pub mod near;
pub mod networks;
pub mod path;
pub mod path_refiner;
pub mod phrasing;
pub mod program;
pub mod pull;
pub mod refine;
pub mod samples;
pub mod soles;
pub mod steps;
pub mod synthesizer;
pub mod take;
