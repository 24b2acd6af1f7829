//! Cost of the motion-matching base per character: one search over the walking frames of
//! `models/matching.bin`, and one walked frame (a search every `SEARCH_EVERY` frames, playback,
//! inertialisation and the pull towards the route in between). `cargo bench --bench matching`.
//! In wasm32 the same two figures come from the web page's `?matchbench=1` mode (criterion does not
//! run in a browser): the browser test writes them to `web/test-output/matching-bench.json`.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use scenewalk::body::{Pose, Skeleton};
use scenewalk::motion::matching::MatchingDb;
use scenewalk::synth::matching::{COST_ROUTE, Locomotion, Walker};

fn bench_matching(c: &mut Criterion) {
    let skel = Skeleton::canonical();
    let path = scenewalk::nn::models_dir().join(scenewalk::synth::networks::MATCHING_FILE);
    let db = MatchingDb::load(skel, &path).expect("models/matching.bin");
    let mut group = c.benchmark_group("matching");
    group.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    let start = Pose::rest(skel);
    let loco = Locomotion::new(&db, None);
    let route = COST_ROUTE;
    group.bench_function("search", |b| {
        let mut w = Walker::new(&db, skel, &loco, &start, &start, 0.0).unwrap();
        b.iter(|| w.search_once(&route));
    });
    // A whole walk, reported per frame it makes.
    let frames = Walker::new(&db, skel, &loco, &start, &start, 0.0).unwrap().walk(&route, None).0.poses.len();
    group.throughput(criterion::Throughput::Elements(frames as u64));
    group.bench_function("walk_per_frame", |b| {
        b.iter(|| Walker::new(&db, skel, &loco, &start, &start, 0.0).unwrap().walk(&route, None));
    });
    group.finish();
}

criterion_group!(benches, bench_matching);
criterion_main!(benches);
