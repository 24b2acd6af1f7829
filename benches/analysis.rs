//! Scene import and analysis time against triangle count: the default apartment (2.1k triangles)
//! with every triangle split into four, 1 to 5 times (8.5k, 34k, 135k, 542k, 2.2M triangles: the same
//! shapes, finer meshes), read back from GLB bytes (import, unit detection, room splitting) and
//! analysed whole (BVH, floor, SDF, walkable grid, objects), with the process' peak memory after each.
//! Then the same scene as a scan (`scene::scan`: one fused surface at 5, 3.5 and 2.5 cm), whose import
//! also cuts it into floor, walls and furniture.
//! `cargo bench --bench analysis` (the figures are in the README).

use std::sync::Arc;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use scenewalk::scene::{self, Mesh, Scene};

/// Every triangle of `mesh` split at its edge midpoints into four.
fn split(mesh: &Mesh) -> Mesh {
    let mut out = Mesh { color: mesh.color, ..Default::default() };
    for t in mesh.triangles() {
        let [a, b, c] = t;
        let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
        for tri in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
            let base = out.positions.len() as u32;
            out.positions.extend(tri);
            out.indices.extend([base, base + 1, base + 2]);
        }
    }
    out.compute_normals();
    out
}

/// The default scene with every triangle split `times` times.
fn scene_of(times: usize) -> Scene {
    let mut s = scene::procedural::default_scene();
    for _ in 0..times {
        for m in s.objects.iter_mut().flat_map(|o| o.meshes.iter_mut()) {
            *m = split(m);
        }
    }
    s
}

/// Peak resident memory of this process so far, MiB (Linux).
fn peak_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse::<f64>().ok().map(|kb| kb / 1024.0)
}

fn bench_analysis(c: &mut Criterion) {
    let mut group = c.benchmark_group("analysis");
    group.sample_size(10).warm_up_time(Duration::from_millis(100)).measurement_time(Duration::from_secs(5));
    for times in 1..=5 {
        let s = scene_of(times);
        let n = s.triangle_count();
        let glb = scene::export::to_glb(&s).expect("export");
        group.bench_with_input(BenchmarkId::new("import", n), &glb, |b, glb| {
            b.iter(|| scene::import::from_bytes(glb, "split", None).expect("import"));
        });
        let s = Arc::new(s);
        group.bench_with_input(BenchmarkId::new("analyse", n), &s, |b, s| {
            b.iter(|| scene::analyse(s.clone(), Default::default(), |_| {}, || false).expect("analysis"));
        });
        eprintln!("analysis of {n} triangles: peak memory so far {:.0} MiB", peak_mib().unwrap_or(f64::NAN));
    }
    for voxel in [0.05, 0.035, 0.025] {
        let solid = scene::procedural::default_scene();
        let s = scene::scan::scanned(&solid, voxel);
        let n = s.triangle_count();
        let glb = scene::export::to_glb(&s).expect("export");
        group.bench_with_input(BenchmarkId::new("scan import", n), &glb, |b, glb| {
            b.iter(|| scene::import::from_bytes(glb, "scan", None).expect("import"));
        });
        let s = Arc::new(scene::import::from_bytes(&glb, "scan", None).expect("import"));
        eprintln!("scan of {n} triangles at {voxel} m: {} objects after the cut", s.objects.len());
        group.bench_with_input(BenchmarkId::new("scan analyse", n), &s, |b, s| {
            b.iter(|| scene::analyse(s.clone(), Default::default(), |_| {}, || false).expect("analysis"));
        });
        eprintln!("analysis of the scan: peak memory so far {:.0} MiB", peak_mib().unwrap_or(f64::NAN));
    }
    group.finish();
}

criterion_group!(benches, bench_analysis);
criterion_main!(benches);
