//! The geometry-first analysis on a labelled corpus (`scene::corpus`): random rooms from the
//! Quaternius pack, named, stripped, turned, Z up in centimetres, joined into one mesh and scanned
//! (one fused surface). Per class precision and recall of at least 95 %, no lying surface on anything
//! but a bed or a sofa, and 98 % of seats, sofas and beds found within 5 cm of their height. Prints the table (`-- --nocapture`;
//! `SCENEWALK_CORPUS=10,99` draws other rooms).

use std::path::Path;
use std::sync::Arc;

use scenewalk::scene::{self, corpus};

#[test]
fn corpus_classes_lying_surfaces_and_heights() {
    let furniture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/furniture/quaternius-house-interior");
    if !furniture.is_dir() {
        eprintln!("note: {} is missing; corpus test skipped", furniture.display());
        return;
    }
    // Another draw of rooms: SCENEWALK_CORPUS=ROOMS,SEED (a held-out check; the test's is 8,11).
    let (count, seed) = std::env::var("SCENEWALK_CORPUS")
        .ok()
        .and_then(|v| v.split_once(',').and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?))))
        .unwrap_or((8, 11));
    let rooms = corpus::rooms(&furniture, count, seed).expect("corpus rooms");
    let mut score = corpus::Score::default();
    let mut by_variant: Vec<corpus::Score> = vec![Default::default(); corpus::Variant::ALL.len()];
    for room in &rooms {
        let a = scene::analyse(Arc::new(room.scene.clone()), Default::default(), |_| {}, || false).expect("analysis");
        score.add(room, &a);
        by_variant[corpus::Variant::ALL.iter().position(|v| *v == room.variant).unwrap()].add(room, &a);
    }
    for (v, s) in corpus::Variant::ALL.iter().zip(&by_variant) {
        println!("{}: {}", v.label(), s.summary());
    }
    println!("{}", score.table());
    for (what, e) in score.height_misses(0.05) {
        println!("height off by {:.0} cm: {what}", e * 100.0);
    }
    for c in &score.confusions {
        println!("confused: {c}");
    }
    for l in &score.false_lie {
        println!("false lie: {l}");
    }
    for c in corpus::Class::ALL {
        let (p, r) = score.precision_recall(c);
        assert!(p >= 0.95 && r >= 0.95, "{c:?}: precision {p}, recall {r}\n{}", score.table());
    }
    assert!(score.false_lie.is_empty(), "{:?}", score.false_lie);
    // A 30 cm cushion turned 45 degrees on the 5 cm raster can lose its backrest (2 % of the seats).
    let missed = score.height_misses(0.05).len() as f32 / score.heights.len() as f32;
    assert!(missed <= 0.02, "{missed} of seats and beds not found within 5 cm");
}
