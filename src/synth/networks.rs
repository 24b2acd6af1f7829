//! The trained decoders (models/*.onnx with their cards) behind typed calls: tensors in the
//! layouts the model cards name, converted from and to poses here and nowhere else; and the
//! motion-matching database (models/matching.bin), the other thing made from the data that every
//! take needs.

use std::sync::{Arc, Mutex, OnceLock};

use glam::{Quat, Vec3};
use rand::Rng;

use crate::body::{JOINT_COUNT, NET_JOINTS, Pose, Skeleton, rot6d};
use crate::motion::clip::Action;
use crate::motion::matching::MatchingDb;
use crate::nn::{Backend, Model, NnError, Tensor};

use crate::contract::MOTION_FRAME_DIM as FRAME_DIM;
pub use crate::contract::{LATENT, PIECE_FRAMES};

pub struct Networks {
    pose: Model,
    place: Model,
    /// The Neural Mapper in two graphs: the scene encoder of a cell's BPS feature (run once per
    /// scene, [`super::mapper::cell_contexts`]) and the decoder that samples each map from it.
    mapper_context: Model,
    mapper: Model,
    /// The paper's motion transformer, which only the `network` base and the samples window use:
    /// loaded with the others natively; on the web fetched on first use
    /// ([`Networks::load_motion_yielding`]), so the default page does not download its 9 MB.
    motion: OnceLock<Model>,
    /// The Path Refiner over the matching base ([`super::path_refiner`]).
    path: Model,
    /// The Motion Synthesizer over the matching base ([`super::synthesizer`]).
    synth: Model,
    /// Batch-1 exports of the pose and place decoders, for the calls with one row (the anchors of a
    /// program); `None` where models/ (or the site) has none.
    pose_one: Option<Model>,
    place_one: Option<Model>,
    matching: Arc<MatchingDb>,
    /// The database scaled for bodies of other sizes ([`Networks::matching_for`]), by scale's bits.
    scaled: Mutex<Vec<(u32, Arc<MatchingDb>)>>,
}

/// The database file beside the models.
pub const MATCHING_FILE: &str = "matching.bin";

fn read_matching(bytes: &[u8], file: &str) -> Result<MatchingDb, NnError> {
    MatchingDb::from_bytes(Skeleton::canonical(), bytes, file).map_err(|e| NnError::Matching(e.to_string()))
}

/// `wide`, or `one` for a single row when there is one.
fn fitting<'a>(wide: &'a Model, one: &'a Option<Model>, rows: usize) -> &'a Model {
    match one {
        Some(m) if rows == 1 => m,
        _ => wide,
    }
}

/// A model card's ONNX file under the site's `models/`, and the version its cache copy is kept
/// under (the file's hash as the card names it, else the card's own).
#[cfg(target_arch = "wasm32")]
fn card_file(json: &str, label: &str) -> Result<(String, String), NnError> {
    let card = crate::nn::ModelCard::from_json(json, label)?;
    let version = card.expected_sha256().unwrap_or_else(|| crate::nn::sha256_hex(json.as_bytes()));
    Ok((format!("models/{}", card.onnx_file()), version))
}

/// A standard normal latent vector (Box-Muller on the seeded stream).
pub fn latent(rng: &mut impl Rng) -> [f32; LATENT] {
    std::array::from_fn(|_| {
        let (u, v): (f32, f32) = (rng.random::<f32>().max(1e-7), rng.random());
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    })
}

fn batch_of(model: &Model, input: &str) -> usize {
    model.card().input(input).and_then(|s| s.fixed_shape()).and_then(|s| s.first().copied()).unwrap_or(1)
}

fn pose_from(rot: &[f32], root_height: f32) -> Pose {
    let mut rotations = vec![Quat::IDENTITY; JOINT_COUNT];
    for (k, &j) in NET_JOINTS.iter().enumerate() {
        let r: [f32; 6] = rot[k * 6..k * 6 + 6].try_into().unwrap_or([1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        rotations[j] = rot6d::to_quat(&r);
    }
    Pose { root: Vec3::new(0.0, root_height, 0.0), rotations }
}

fn rot_rows(pose: &Pose) -> Vec<f32> {
    NET_JOINTS.iter().flat_map(|&j| rot6d::from_quat(pose.rotations[j])).collect()
}

/// Runs `model` on `rows` of per-sample inputs, padding to its fixed batch; returns `count` rows of
/// each output.
fn run_batched(model: &Model, inputs: &[(&str, usize, &[f32])], count: usize) -> Result<Vec<Vec<f32>>, NnError> {
    let batch = batch_of(model, inputs[0].0);
    let mut outputs: Vec<Vec<f32>> = Vec::new();
    for start in (0..count).step_by(batch.max(1)) {
        let n = batch.min(count - start);
        let mut tensors = Vec::with_capacity(inputs.len());
        for (name, width, data) in inputs {
            let spec = model.card().input(name).and_then(|s| s.fixed_shape()).unwrap_or(vec![batch, *width]);
            let mut chunk = vec![0.0; batch * width];
            chunk[..n * width].copy_from_slice(&data[start * width..(start + n) * width]);
            tensors.push((*name, Tensor::new(spec, chunk)?));
        }
        let out = model.run(&tensors)?;
        if outputs.is_empty() {
            outputs = vec![Vec::new(); out.len()];
        }
        for (o, t) in outputs.iter_mut().zip(&out) {
            let width = t.data.len() / batch;
            o.extend_from_slice(&t.data[..n * width]);
        }
    }
    Ok(outputs)
}

/// A piece's canonical frame (the motion networks' training frame): its first root on the floor at
/// the origin, its heading turned to 0.
struct Canonical {
    heading: f32,
    origin: Vec3,
    turn: Quat,
}

impl Canonical {
    fn of(start: &Pose) -> Canonical {
        let heading = start.heading();
        Canonical { heading, origin: Vec3::new(start.root.x, 0.0, start.root.z), turn: Quat::from_rotation_y(-heading) }
    }

    fn local(&self, p: Vec3) -> Vec3 {
        self.turn * (p - self.origin)
    }

    /// The frame feature of `pose` here: the 6D rotations (the root's turned), then the root.
    fn feature(&self, pose: &Pose) -> Vec<f32> {
        let mut f = rot_rows(&pose.rotate_about_y(-self.heading));
        f.extend_from_slice(&self.local(pose.root).to_array());
        f
    }
}

/// A placed candidate for the Place Refiner: where and how it faces, and its scene context.
pub struct PlaceQuery<'a> {
    pub pose: &'a Pose,
    /// Scene points relative to (candidate x, floor, candidate z), turned by -candidate facing (the
    /// candidate's heading turned by the pose's [`Pose::facing`] less its heading).
    pub points: &'a [[f32; 3]],
}

impl Networks {
    /// The networks from `models/` (the Mapper as its two graphs) and the batch-1 variants found there, on
    /// `backend` (native).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn load(backend: Backend) -> Result<Networks, NnError> {
        let optional = |name: &str| -> Result<Option<Model>, NnError> {
            let present = crate::nn::models_dir().join(format!("{name}.json")).is_file();
            present.then(|| Model::named(name, backend)).transpose()
        };
        Ok(Networks {
            pose: Model::named("pose", backend)?,
            place: Model::named("place_refiner", backend)?,
            mapper_context: Model::named("mapper_context", backend)?,
            mapper: Model::named("mapper", backend)?,
            motion: OnceLock::from(Model::named("motion", backend)?),
            path: Model::named("path_refiner", backend)?,
            synth: Model::named("synthesizer", backend)?,
            pose_one: optional("pose_b1")?,
            place_one: optional("place_refiner_b1")?,
            matching: {
                let path = crate::nn::models_dir().join(MATCHING_FILE);
                let bytes =
                    std::fs::read(&path).map_err(|source| NnError::Io { path: path.display().to_string(), source })?;
                Arc::new(read_matching(&bytes, &path.display().to_string())?)
            },
            scaled: Mutex::default(),
        })
    }

    /// The models but the motion transformer, their batch-1 exports where the site has them, and the
    /// matching database for the web app, from the site's `models/` folder:
    /// the cards first (small; each names its file's hash), then every file at once, from the page's
    /// Cache Storage where a copy of that hash is there; then the models one by one, the browser
    /// drawing between them. `progress` hears each step, for the status bar.
    #[cfg(target_arch = "wasm32")]
    pub async fn load_yielding(backend: Backend, progress: &dyn Fn(String)) -> Result<Networks, NnError> {
        // The six graphs every base uses, then the batch-1 exports when the site has them (a Place
        // Refiner call on one candidate is 3 ms in wasm at batch 1, 51 ms at the fixed 16).
        const NAMES: [&str; 8] = [
            "pose",
            "place_refiner",
            "mapper_context",
            "mapper",
            "path_refiner",
            "synthesizer",
            "pose_b1",
            "place_refiner_b1",
        ];
        const REQUIRED: usize = 6;
        let started = web_time::Instant::now();
        let text = async |url: &str| -> Result<String, NnError> {
            let bytes = crate::fetch::bytes(url).await.map_err(|reason| NnError::Fetch { url: url.into(), reason })?;
            Ok(String::from_utf8_lossy(&bytes).into_owned())
        };
        // (card label, card JSON, file URL, version, index in NAMES), the matching database last (its
        // JSON is its card).
        let labels: Vec<String> =
            NAMES.iter().map(|n| format!("models/{n}.json")).chain(["models/matching.json".into()]).collect();
        let jsons = futures_util::future::join_all(labels.iter().map(|l| text(l))).await;
        let mut files = Vec::with_capacity(labels.len());
        for (k, (label, json)) in labels.into_iter().zip(jsons).enumerate() {
            let json = match json {
                Ok(json) => json,
                Err(_) if (REQUIRED..NAMES.len()).contains(&k) => continue,
                Err(e) => return Err(e),
            };
            let (url, version) = if k < NAMES.len() {
                card_file(&json, &label)?
            } else {
                (format!("models/{MATCHING_FILE}"), crate::nn::sha256_hex(json.as_bytes()))
            };
            files.push((label, json, url, version, k));
        }

        let total = files.len();
        let (done, cached_files) = (&std::cell::Cell::new(0), &std::cell::Cell::new(0));
        let fetches = files.iter().map(|(_, _, url, version, _)| async move {
            let (bytes, cached) = crate::fetch::cached_bytes(url, &version[..16.min(version.len())])
                .await
                .map_err(|reason| NnError::Fetch { url: url.clone(), reason })?;
            done.set(done.get() + 1);
            cached_files.set(cached_files.get() + usize::from(cached));
            let from = if cached { "from the cache" } else { "downloaded" };
            let mb = bytes.len() as f64 / 1e6;
            progress(format!("networks: {} of {total} files ({url}, {mb:.1} MB, {from})", done.get()));
            Ok::<_, NnError>(bytes)
        });
        let bytes = futures_util::future::join_all(fetches).await.into_iter().collect::<Result<Vec<_>, _>>()?;
        let (seconds, cached) = (started.elapsed().as_secs_f64(), cached_files.get());
        log::info!(
            "scenewalk: the networks' {total} files fetched ({cached} of {total} from the cache) in {seconds:.2} s"
        );

        let matching = read_matching(&bytes[total - 1], &files[total - 1].2)?;
        let load = async |k: usize| -> Result<Option<Model>, NnError> {
            let Some(at) = files.iter().position(|f| f.4 == k) else { return Ok(None) };
            let (label, json, url, _, _) = &files[at];
            progress(format!("networks: loading {url}"));
            crate::par::yield_now().await;
            Model::from_bytes(&bytes[at], json, label, backend).map(Some)
        };
        let required = async |k: usize| {
            let url = format!("models/{}.json", NAMES[k]);
            load(k).await?.ok_or(NnError::Fetch { url, reason: "not fetched".into() })
        };
        let (pose, place, mapper_context, mapper) =
            (required(0).await?, required(1).await?, required(2).await?, required(3).await?);
        let (path, synth) = (required(4).await?, required(5).await?);
        let (pose_one, place_one) = (load(6).await?, load(7).await?);
        log::info!("scenewalk: the networks ready {:.2} s after the first request", started.elapsed().as_secs_f64());
        let (matching, scaled, motion) = (Arc::new(matching), Mutex::default(), OnceLock::new());
        Ok(Networks { pose, place, mapper_context, mapper, motion, path, synth, pose_one, place_one, matching, scaled })
    }

    /// The motion transformer for the web app, fetched (or read from the page's Cache Storage) and
    /// loaded the first time a take or sample asks for it; nothing to do once it is loaded.
    #[cfg(target_arch = "wasm32")]
    pub async fn load_motion_yielding(&self, backend: Backend, progress: &dyn Fn(String)) -> Result<(), NnError> {
        if self.motion.get().is_some() {
            return Ok(());
        }
        let label = "models/motion.json";
        let fetched = |url: &str, reason| NnError::Fetch { url: url.into(), reason };
        let json = crate::fetch::bytes(label).await.map_err(|r| fetched(label, r))?;
        let json = String::from_utf8_lossy(&json).into_owned();
        let (url, version) = card_file(&json, label)?;
        let started = web_time::Instant::now();
        progress(format!("networks: fetching {url} (the motion transformer, on first use)"));
        let (bytes, cached) =
            crate::fetch::cached_bytes(&url, &version[..16.min(version.len())]).await.map_err(|r| fetched(&url, r))?;
        progress(format!("networks: loading {url}"));
        crate::par::yield_now().await;
        let model = Model::from_bytes(&bytes, &json, label, backend)?;
        let (mb, from) = (bytes.len() as f64 / 1e6, if cached { "from the cache" } else { "downloaded" });
        let seconds = started.elapsed().as_secs_f64();
        log::info!("scenewalk: the motion transformer ({url}, {mb:.1} MB, {from}) loaded in {seconds:.2} s");
        // A second request that fetched it meanwhile set the same model: either one is kept.
        let _ = self.motion.set(model);
        Ok(())
    }

    /// The motion-matching database.
    pub fn matching(&self) -> &MatchingDb {
        &self.matching
    }

    /// The database for a body of `skel`'s size: scaled by its rest pelvis height against the
    /// canonical body's, so a taller character's clips stand as tall and step as far as its legs
    /// reach (made once per size).
    pub fn matching_for(&self, skel: &Skeleton) -> Arc<MatchingDb> {
        let canonical = Skeleton::canonical().offsets[0].y;
        let k = skel.offsets.first().map_or(1.0, |o| o.y / canonical);
        if !k.is_finite() || (k - 1.0).abs() < 1e-3 {
            return self.matching.clone();
        }
        let mut scaled = self.scaled.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, db)) = scaled.iter().find(|(bits, _)| *bits == k.to_bits()) {
            return db.clone();
        }
        let db = Arc::new(self.matching.scaled(k));
        scaled.push((k.to_bits(), db.clone()));
        db
    }

    /// The pose model's action order (its card's `actions`).
    fn actions(&self) -> Vec<String> {
        let list = self.pose.card().extra.get("actions").and_then(|v| v.as_array()).cloned().unwrap_or_default();
        list.iter().filter_map(|v| v.as_str().map(str::to_owned)).collect()
    }

    /// Poses for `action`, one per latent, heading-free (facing +Z) with the root over the origin.
    pub fn sample_poses(&self, action: Action, zs: &[[f32; LATENT]]) -> Result<Vec<Pose>, NnError> {
        let actions = self.actions();
        let k = actions.iter().position(|a| a == action.name()).unwrap_or(action.index());
        let width = actions.len().max(Action::ALL.len());
        let mut onehot = vec![0.0; zs.len() * width];
        for i in 0..zs.len() {
            onehot[i * width + k] = 1.0;
        }
        let z: Vec<f32> = zs.iter().flatten().copied().collect();
        let pose = fitting(&self.pose, &self.pose_one, zs.len());
        let out = run_batched(pose, &[("z", LATENT, &z), ("action", width, &onehot)], zs.len())?;
        Ok((0..zs.len()).map(|i| pose_from(&out[0][i * 150..(i + 1) * 150], out[1][i])).collect())
    }

    /// Offsets (dx, dz in the candidate frame, dheading) for each query.
    pub fn place_offsets(&self, queries: &[PlaceQuery<'_>], zs: &[[f32; LATENT]]) -> Result<Vec<[f32; 3]>, NnError> {
        let n = queries.len();
        let z: Vec<f32> = zs.iter().flatten().copied().collect();
        // Facing-free, as trained: a lying body's heading (the Hips' +Z, pointing up) is noise.
        let facing_free = |p: &Pose| p.with_heading(super::matching::wrap(p.heading() - p.facing()));
        let rot: Vec<f32> = queries.iter().flat_map(|q| rot_rows(&facing_free(q.pose))).collect();
        let heights: Vec<f32> = queries.iter().map(|q| q.pose.root.y).collect();
        // The card says how many context points the PointNet takes.
        let count = self
            .place
            .card()
            .input("points")
            .and_then(|s| s.fixed_shape())
            .and_then(|s| s.get(1).copied())
            .unwrap_or(crate::scene::points::CONTEXT_POINTS);
        let mut points = Vec::with_capacity(n * count * 3);
        for q in queries {
            for k in 0..count {
                let p = q.points.get(k % q.points.len().max(1)).copied().unwrap_or([0.0; 3]);
                points.extend_from_slice(&p);
            }
        }
        let out = run_batched(
            fitting(&self.place, &self.place_one, n),
            &[("z", LATENT, &z), ("rot6d", 150, &rot), ("root_height", 1, &heights), ("points", count * 3, &points)],
            n,
        )?;
        Ok((0..n).map(|i| [out[0][i * 3], out[0][i * 3 + 1], out[0][i * 3 + 2]]).collect())
    }

    /// The Mapper's scene contexts of `cells` BPS features, cell-major.
    pub fn mapper_contexts(&self, bps: &[f32], cells: usize) -> Result<Vec<f32>, NnError> {
        let width = bps.len() / cells.max(1);
        Ok(run_batched(&self.mapper_context, &[("bps", width, bps)], cells)?.swap_remove(0))
    }

    /// Moving-direction distributions (bins of direction01) for the cells' scene contexts
    /// ([`Networks::mapper_contexts`]), one latent for all.
    pub fn directions(&self, contexts: &[f32], cells: usize, z: &[f32; LATENT]) -> Result<Vec<Vec<f32>>, NnError> {
        let zs: Vec<f32> = (0..cells).flat_map(|_| z.iter().copied()).collect();
        let width = contexts.len() / cells.max(1);
        let out = run_batched(&self.mapper, &[("z", LATENT, &zs), ("context", width, contexts)], cells)?;
        let bins = out[0].len() / cells.max(1);
        Ok(out[0].chunks(bins.max(1)).map(|c| c.to_vec()).collect())
    }

    /// The Motion Synthesizer's upper-body residuals ([`super::synthesizer::UPPER_DIMS`] values per
    /// frame, [`PIECE_FRAMES`] frames) for `chunks` of a walk (the pose before each chunk, whose root
    /// and heading set its canonical frame, and the chunk's frames), one per latent of `zs`.
    pub fn synthesize(&self, chunks: &[(&Pose, &[Pose])], zs: &[[f32; LATENT]]) -> Result<Vec<Vec<f32>>, NnError> {
        let mut base = Vec::with_capacity(chunks.len() * PIECE_FRAMES * FRAME_DIM);
        for (origin, frames) in chunks {
            let frame = Canonical::of(origin);
            for k in 0..PIECE_FRAMES {
                base.extend(frame.feature(frames.get(k).or(frames.last()).unwrap_or(origin)));
            }
        }
        let z: Vec<f32> = zs.iter().flatten().copied().collect();
        let out =
            run_batched(&self.synth, &[("z", LATENT, &z), ("base", PIECE_FRAMES * FRAME_DIM, &base)], chunks.len())?;
        let width = PIECE_FRAMES * super::synthesizer::UPPER_DIMS;
        Ok(out[0].chunks(width).take(chunks.len()).map(<[f32]>::to_vec).collect())
    }

    /// 60 frames from `start` to `end` along `path` (per frame: position on the floor and
    /// orientation, world), for latent `z`. Returns world poses.
    pub fn motion(
        &self,
        start: &Pose,
        end: &Pose,
        path: &[(Vec3, f32)],
        z: &[f32; LATENT],
    ) -> Result<Vec<Pose>, NnError> {
        let frame = Canonical::of(start);
        let (h0, origin) = (frame.heading, frame.origin);
        let local = |p: Vec3| frame.local(p);
        let mut s = frame.feature(start);
        s[150] = 0.0;
        s[152] = 0.0;
        let e = frame.feature(end);
        let mut p = Vec::with_capacity(PIECE_FRAMES * 4);
        for k in 0..PIECE_FRAMES {
            let (pos, o) = path.get(k).copied().unwrap_or((end.root, end.heading()));
            let q = local(pos);
            let o = o - h0;
            p.extend_from_slice(&[q.x, q.z, o.sin(), o.cos()]);
        }
        let model = self.motion.get().ok_or(NnError::NotLoaded { name: "motion" })?;
        let out = run_batched(
            model,
            &[("z", LATENT, z), ("start", FRAME_DIM, &s), ("end", FRAME_DIM, &e), ("path", PIECE_FRAMES * 4, &p)],
            1,
        )?;
        let back = Quat::from_rotation_y(h0);
        Ok(out[0]
            .chunks(FRAME_DIM)
            .take(PIECE_FRAMES)
            .map(|f| {
                let mut pose = pose_from(&f[..150], 0.0).rotate_about_y(h0);
                pose.root = back * Vec3::new(f[150], f[151], f[152]) + origin;
                pose
            })
            .collect())
    }

    /// The Path Refiner's trajectories along `pieces` (each [`PIECE_FRAMES`] planned samples: floor
    /// position and tangent orientation, world), one per latent of `zs`: the root's floor positions
    /// at frames 1..60, world, at the planned samples' height. Each piece's frame is its start
    /// (`starts`: floor point and heading), as the network was trained.
    pub fn refine_paths(
        &self,
        pieces: &[Vec<(Vec3, f32)>],
        starts: &[(Vec3, f32)],
        zs: &[[f32; LATENT]],
    ) -> Result<Vec<Vec<Vec3>>, NnError> {
        let mut p = Vec::with_capacity(pieces.len() * PIECE_FRAMES * 4);
        for (piece, &(origin, h0)) in pieces.iter().zip(starts) {
            let turn = Quat::from_rotation_y(-h0);
            for k in 0..PIECE_FRAMES {
                let (pos, o) = piece.get(k).or(piece.last()).copied().unwrap_or((origin, h0));
                let q = turn * (pos - origin);
                p.extend_from_slice(&[q.x, q.z, (o - h0).sin(), (o - h0).cos()]);
            }
        }
        let z: Vec<f32> = zs.iter().flatten().copied().collect();
        let out = run_batched(&self.path, &[("z", LATENT, &z), ("path", PIECE_FRAMES * 4, &p)], pieces.len())?;
        Ok(out[0]
            .chunks(PIECE_FRAMES * 2)
            .zip(pieces.iter().zip(starts))
            .map(|(xz, (piece, &(origin, h0)))| {
                let back = Quat::from_rotation_y(h0);
                xz.chunks(2)
                    .zip(piece)
                    .map(|(q, (planned, _))| {
                        let w = back * Vec3::new(q[0], 0.0, q[1]) + origin;
                        Vec3::new(w.x, planned.y, w.z)
                    })
                    .collect()
            })
            .collect())
    }

    pub fn mapper_bins(&self) -> usize {
        self.mapper.card().outputs.first().and_then(|o| o.fixed_shape()).and_then(|s| s.get(1).copied()).unwrap_or(16)
    }
}
