//! Retargeting real clips onto the canonical body: bone lengths are the body's, limb directions follow
//! the source, the body faces where it walks, planted feet stand on the floor within 2 cm, and foot
//! skating is not worse than the source's. Also the derived clips: seated buttocks on the seat without
//! sinking in, lying bodies on the surface. Skips with a note when ../shared/data is absent.

use std::path::{Path, PathBuf};

use glam::Vec3;
use scenewalk::body::{BodyModel, Joint, Skeleton};
use scenewalk::dataset::{library, sources};
use scenewalk::motion::clip::Action;
use scenewalk::motion::feet;
use scenewalk::motion::load::{LoadOptions, load_source};
use scenewalk::motion::retarget::retarget;
use scenewalk::motion::rigs;

fn data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    d.is_dir().then_some(d).or_else(|| {
        eprintln!("note: ../shared/data is missing; retargeting tests skipped");
        None
    })
}

fn clips(data: &Path) -> Vec<PathBuf> {
    [
        "bandai-namco/dataset-2/data/dataset-2_walk_normal_001.bvh",
        "bandai-namco/dataset-2/data/dataset-2_walk-turn-left_elderly_001.bvh",
        "bandai-namco/dataset-1/data/dataset-1_walk_happy_001.bvh",
        "hdm05/HDM_bd_squat1Reps_001_120.amc",
        "hdm05/HDM_tr_lieDownFloor_019_120.amc",
        "deepmimic/humanoid3d_walk.txt",
        "deepmimic/humanoid3d_getup_faceup.txt",
    ]
    .iter()
    .map(|f| data.join(f))
    .collect()
}

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn bone_lengths_are_the_bodys_and_limbs_point_where_the_source_limbs_point() {
    let Some(data) = data() else { return };
    let skel = Skeleton::canonical();
    let rest = skel.rest_positions();
    for path in clips(&data) {
        let source = load_source(&path, &LoadOptions::default()).unwrap();
        let rig = rigs::detect(&source.skeleton).unwrap();
        let done = retarget(&source, skel).unwrap();
        let name = path.file_name().unwrap().to_string_lossy();
        // Source frame k/30 s is frame k*fps/30 of the source.
        let step = source.fps / 30.0;
        let mut worst: f32 = 0.0;
        for (k, pose) in done.poses.iter().enumerate().step_by(7) {
            let p = skel.joint_positions(pose);
            for j in 1..p.len() {
                let parent = skel.parents[j].unwrap();
                let len = p[j].distance(p[parent]);
                let want = rest[j].distance(rest[parent]);
                assert!((len - want).abs() < 1e-4, "{name}: bone {j} is {len} m, the body's is {want} m");
            }
            let t = ((k as f32 * step).round() as usize).min(source.frame_count() - 1);
            let s = source.joint_positions(t);
            let at = |m: rigs::Mark| match m {
                rigs::Mark::Joint(n) => s[source.skeleton.index(n).unwrap()],
                rigs::Mark::EndSite(_) => unreachable!(),
            };
            // Thighs, shins and upper arms, both sides.
            for side in 0..2 {
                let (hip, knee, ankle) = (at(rig.hip[side]), at(rig.knee[side]), at(rig.ankle[side]));
                let (shoulder, elbow) = (at(rig.shoulder[side]), at(rig.elbow[side]));
                let l = if side == 0 {
                    [Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot, Joint::LeftArm, Joint::LeftForeArm]
                } else {
                    [Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot, Joint::RightArm, Joint::RightForeArm]
                }
                .map(|j| p[j as usize]);
                worst = worst.max(angle_deg(l[1] - l[0], knee - hip)).max(angle_deg(l[4] - l[3], elbow - shoulder));
                // The shin may bend away from the source where a planted foot is pinned.
                let shin = angle_deg(l[2] - l[1], ankle - knee);
                assert!(shin < 25.0, "{name} frame {k}: shin {shin:.1} deg off the source");
            }
        }
        assert!(worst < 20.0, "{name}: a limb is {worst:.1} deg off the source direction");
    }
}

#[test]
fn planted_feet_stand_on_the_floor_and_skating_does_not_grow() {
    let Some(data) = data() else { return };
    let skel = Skeleton::canonical();
    for path in clips(&data) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let source = load_source(&path, &LoadOptions::default()).unwrap();
        let done = retarget(&source, skel).unwrap();
        let tracks = feet::canonical(skel, &done.poses);
        let mut heights = Vec::new();
        // Standing: the pelvis above 80% of its rest height (lying feet rest on their heels).
        let standing = skel.rest_positions()[0].y * 0.8;
        for (t, c) in done.contacts.iter().enumerate().filter(|(t, _)| done.poses[*t].root.y > standing) {
            for side in 0..2 {
                if c[side] {
                    let h = |k: usize| tracks.points[t][k].y - tracks.planted_height[k];
                    heights.push(h(2 * side).min(h(2 * side + 1)));
                }
            }
        }
        assert!(!heights.is_empty(), "{name}: no planted foot while standing");
        heights.sort_by(f32::total_cmp);
        let p = |q: f32| heights[((heights.len() - 1) as f32 * q) as usize];
        assert!(p(0.05) > -0.02 && p(0.95) < 0.02, "{name}: planted feet at {:.3}..{:.3} m (5-95%)", p(0.05), p(0.95));
        let r = &done.report;
        assert!(
            r.skate_final <= r.skate_source + 0.05,
            "{name}: skating {} cm/frame after, {} in the source",
            r.skate_final,
            r.skate_source
        );
        eprintln!(
            "{name}: skating source {:.3} solved {:.3} final {:.3} cm/frame",
            r.skate_source, r.skate_solved, r.skate_final
        );
    }
}

#[test]
fn walkers_face_where_they_walk() {
    let Some(data) = data() else { return };
    let skel = Skeleton::canonical();
    for file in ["bandai-namco/dataset-2/data/dataset-2_walk_normal_001.bvh", "deepmimic/humanoid3d_walk.txt"] {
        let source = load_source(data.join(file), &LoadOptions::default()).unwrap();
        let done = retarget(&source, skel).unwrap();
        let (a, b) = (done.poses.first().unwrap(), done.poses.last().unwrap());
        let travel = Vec3::new(b.root.x - a.root.x, 0.0, b.root.z - a.root.z);
        let mean_heading =
            done.poses.iter().map(|p| Vec3::new(p.heading().sin(), 0.0, p.heading().cos())).sum::<Vec3>();
        assert!(travel.length() > 1.0, "{file}: walked only {} m", travel.length());
        assert!(
            angle_deg(travel, mean_heading) < 30.0,
            "{file}: faces {:.0} deg away from its walk",
            angle_deg(travel, mean_heading)
        );
    }
}

#[test]
fn derived_sits_rest_on_the_seat_and_lies_on_the_surface() {
    let Some(data) = data() else { return };
    let model = BodyModel::canonical();
    let files: Vec<_> = sources::catalogue(&data, None)
        .into_iter()
        .filter(|f| {
            f.file_name() == "HDM_bd_squat1Reps_001_120.amc" || f.file_name() == "HDM_bd_lieDownFloor_001_120.amc"
        })
        .collect();
    assert_eq!(files.len(), 2);
    let (entries, failures) = library::build(model, &files);
    assert!(failures.is_empty(), "{failures:?}");
    let derived: Vec<_> = entries.iter().filter(|e| e.clip.is_derived()).collect();
    assert_eq!(derived.len(), library::SEAT_HEIGHTS.len() + 2 * library::LIE_HEIGHTS.len());
    for e in derived {
        let c = &e.clip;
        assert!(c.meta.derived.as_deref().is_some_and(|d| d.starts_with("derived:")), "{}: no derivation note", c.name);
        let library::EntryReport::Derived { penetration_fraction, max_penetration, skate, .. } = &e.report else {
            panic!()
        };
        let (action, fraction, depth) =
            if c.name.contains("_sit") { (Action::Sit, 0.01, 0.05) } else { (Action::Lie, 0.05, 0.15) };
        assert!(c.labels.contains(&action), "{}: no {action:?} frame", c.name);
        assert!(
            *penetration_fraction < fraction,
            "{}: {:.3} of the body inside its support",
            c.name,
            penetration_fraction
        );
        assert!(*max_penetration < depth, "{}: {:.3} m deep in its support", c.name, max_penetration);
        assert!(*skate < 1.0, "{}: skating {skate} cm/frame", c.name);
    }
}
