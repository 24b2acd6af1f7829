//! The per-motion figures of `eval::judge` on real walking (the val split's Bandai-Namco clips): what
//! generated motion is held against must itself read as walking. Skips with a note when
//! ../shared/data is absent.

use std::path::Path;

use scenewalk::body::BodyModel;
use scenewalk::dataset::reference;
use scenewalk::eval::judge;

#[test]
fn real_walks_step_at_a_walking_cadence_with_planted_feet() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if !data.is_dir() {
        eprintln!("note: ../shared/data is missing; real-walk figures not checked");
        return;
    }
    let model = BodyModel::canonical();
    let clips = reference::val_walks(model, &data, 4);
    assert_eq!(clips.len(), 4, "four val walking clips");
    for c in &clips {
        let f = judge::motion_figures(&model.skeleton, &c.poses, 0.0);
        assert!(f.walking_s > 2.0, "{}: {f:?}", c.name);
        // People walk at 1.5-2.5 steps a second, left and right in turn, feet still while planted.
        assert!((1.4..2.6).contains(&f.cadence), "{}: {f:?}", c.name);
        assert!(f.alternation > 0.8, "{}: {f:?}", c.name);
        assert!(f.median_slide_cm < 0.5, "{}: {f:?}", c.name);
        assert!(f.max_joint_jump < 0.3, "{}: {f:?}", c.name);
        assert_eq!(f.bind_pose_frames, 0, "{}", c.name);
    }
}
