"""Fast unit tests of the training package: geometry, candidates, windows, metrics, reproducibility."""

import math

import numpy as np
import pytest
import torch

from scenewalk_training import data as D
from scenewalk_training import eval as V
from scenewalk_training import train as T
from scenewalk_training.skeleton import ForwardKinematics, heading_of_6d, matrix_to_rot6d, rot6d_to_matrix, rot_y, rotate_6d_about_y


def test_rot6d_round_trip_and_heading():
    h = torch.linspace(-3.0, 3.0, 7)
    m = rot_y(h)
    r6 = matrix_to_rot6d(m)
    assert torch.allclose(rot6d_to_matrix(r6), m, atol=1e-6)
    assert torch.allclose(heading_of_6d(r6), h, atol=1e-5)
    # turning by -h removes the heading
    assert torch.allclose(heading_of_6d(rotate_6d_about_y(r6, -h)), torch.zeros(7), atol=1e-5)


def test_facing_free_features_of_a_lying_body_are_stable_where_heading_free_ones_are_not():
    # On its back (the Hips' +Z up), tipped 5 degrees towards its feet, or 5 degrees to its side: nearly the
    # same pose. The heading of that +Z swings by 90 degrees between the two; the left-right axis does not.
    back = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    a = 0.087
    about_x = torch.tensor([[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)], [0.0, math.sin(a), math.cos(a)]])
    about_y = torch.tensor([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])
    root6 = matrix_to_rot6d(torch.stack([back @ about_x, back @ about_y]))
    rot6d = torch.zeros(2, 25, 6)
    rot6d[:, :, 0], rot6d[:, :, 4] = 1.0, 1.0
    rot6d[:, 0] = root6
    root = torch.stack([torch.zeros(2), torch.full((2,), 0.5), torch.zeros(2), heading_of_6d(root6)], 1).numpy()
    assert abs(math.remainder(float(root[0, 3] - root[1, 3]), math.tau)) > 1.2, root[:, 3]
    facing = D.canonical_pose_features(rot6d.numpy(), root, yaw="facing")
    heading = D.canonical_pose_features(rot6d.numpy(), root)
    assert np.abs(facing[0] - facing[1]).max() < 0.2, facing[:, :6]
    assert np.abs(heading[0] - heading[1]).max() > 0.7, heading[:, :6]


def test_fk_rest_pose_is_rest_positions(tiny_dataset):
    ds = D.Dataset(tiny_dataset)
    fk = ForwardKinematics(ds.skeleton)
    ident = matrix_to_rot6d(torch.eye(3)).expand(1, 25, 6)
    skel = ds.skeleton
    root = torch.tensor([[0.0, skel.offsets[0][1], skel.offsets[0][2]]])
    pos = fk(ident, root)[0].numpy()
    rest = []
    for j, off in enumerate(skel.offsets):
        p = skel.parents[j]
        rest.append(off if p < 0 else rest[p] + off)
    assert np.abs(pos - np.asarray(rest)[skel.net_joints]).max() < 1e-6
    # The dataset's joints.npy is FK of poses + root.
    P, R, J = ds.arr("poses.npy"), ds.arr("root.npy"), ds.arr("joints.npy")
    assert np.abs(fk(torch.from_numpy(P[:50]), torch.from_numpy(R[:50, :3])).numpy() - J[:50]).max() < 1e-5


def test_candidates_recover_the_true_placement():
    rng = np.random.default_rng(0)
    root = np.stack([rng.uniform(-5, 5, 500), np.full(500, 0.9), rng.uniform(-5, 5, 500), rng.uniform(-math.pi, math.pi, 500)], 1).astype(np.float32)
    cand, t = D.draw_candidates(root, rng)
    assert np.abs(t[:, :2]).max() <= D.CELL * math.sqrt(2) + 1e-5
    assert np.abs(t[:, 2]).max() <= math.pi / 4 + 1e-5
    # candidate centres lie on the 0.2 m grid of cell centres
    assert np.allclose(np.remainder(cand[:, :2] / D.CELL - 0.5 + 1e-4, 1.0), 1e-4, atol=1e-3)
    # candidate + R_y(ch) (dx, 0, dz) = true root; ch + dh = true heading
    c, s = np.cos(cand[:, 2]), np.sin(cand[:, 2])
    x = cand[:, 0] + c * t[:, 0] + s * t[:, 1]
    z = cand[:, 1] - s * t[:, 0] + c * t[:, 1]
    assert np.abs(x - root[:, 0]).max() < 1e-4 and np.abs(z - root[:, 2]).max() < 1e-4
    assert np.abs(D.wrap_angle(cand[:, 2] + t[:, 2] - root[:, 3])).max() < 1e-4
    # a scene point keeps its world position through the candidate frame
    pts = rng.uniform(-1, 1, size=(500, 4, 3)).astype(np.float32)
    pc = D.points_in_candidate_frame(pts, root, cand)
    wx = cand[:, None, 0] + c[:, None] * pc[..., 0] + s[:, None] * pc[..., 2]
    wz = cand[:, None, 1] - s[:, None] * pc[..., 0] + c[:, None] * pc[..., 2]
    assert np.abs(wx - (root[:, None, 0] + pts[..., 0])).max() < 1e-4
    assert np.abs(wz - (root[:, None, 2] + pts[..., 2])).max() < 1e-4


def test_candidate_context_is_the_disc_around_the_candidate():
    rng = np.random.default_rng(1)
    n = 64
    root = np.array([[0.0, 0.9, 0.0, 0.3]] * 3, np.float32)
    cand = np.array([[0.1, 0.1, 0.5], [-0.1, 0.1, -1.2], [0.3, -0.3, 2.0]], np.float32)
    stored = rng.uniform(-1.8, 1.8, size=(3, 2048, 3)).astype(np.float32)
    stored[..., 1] = np.abs(stored[..., 1])
    pc = D.candidate_context(stored, root, cand, n, rng)
    assert pc.shape == (3, n, 3)
    # Only points within the context radius of the candidate, never the same stored point twice.
    assert (np.hypot(pc[..., 0], pc[..., 2]) < D.C.CONTEXT_RADIUS).all()
    assert all(len(np.unique(pc[i], axis=0)) == n for i in range(3))
    # Each is a stored point, in the candidate's frame.
    full = D.points_in_candidate_frame(stored, root, cand)
    for i in range(3):
        d = np.abs(pc[i][:, None, :] - full[i][None]).max(-1).min(1)
        assert d.max() < 1e-5
    # Fewer near points than asked: drawn again; none: zeros.
    few = np.full((2, 2048, 3), 5.0, np.float32)
    few[0, :3] = [[0.1, 0.5, 0.0], [0.0, 1.0, 0.2], [-0.2, 0.1, 0.1]]
    pf = D.candidate_context(few, root[:2], np.zeros((2, 3), np.float32), n, rng)
    assert len(np.unique(pf[0], axis=0)) == 3 and (pf[1] == 0).all()


def test_windows_are_canonical_and_paths_straight(tiny_dataset):
    ds = D.Dataset(tiny_dataset)
    starts = ds.window_starts("train", 10)
    assert len(starts) > 0
    clip = ds.arr("clip.npy")
    assert all(clip[s] == clip[s + D.WINDOW - 1] for s in starts)
    w = ds.windows(starts[:4])["frames"]
    assert w.shape == (4, D.WINDOW, D.MOTION_FRAME_DIM)
    assert torch.allclose(w[:, 0, [150, 152]], torch.zeros(4, 2), atol=1e-5)
    assert torch.allclose(heading_of_6d(w[:, 0, :6]), torch.zeros(4), atol=1e-4)
    p = D.straight_path(w)
    assert p.shape == (4, D.WINDOW - 1, 4)
    assert torch.allclose(p[:, -1, :2], w[:, -1, [150, 152]], atol=1e-5)
    assert torch.allclose(p[..., 2] ** 2 + p[..., 3] ** 2, torch.ones(4, 60), atol=1e-5)


def test_motion_metrics_on_known_tracks():
    planted = np.zeros(4)
    j = np.zeros((1, 4, 25, 3))
    j[0, :, :, 0] = np.array([0.0, 0.01, 0.02, 0.03])[:, None]
    j[0, :, :, 1] = 0.01
    cm, n = V.foot_skating_cm(j, planted)
    assert abs(cm - 1.0) < 1e-6 and n == 12
    j[0, :, :, 1] = 0.2
    assert V.foot_skating_cm(j, planted) == (0.0, 0)
    # constant velocity has no jitter; two identical samples have APD 0 and shifted ones their offset
    assert V.jitter(np.cumsum(np.ones((1, 10, 25, 3)), axis=1)) < 1e-9
    s = np.zeros((2, 5, 25, 3))
    s[1] += 0.1 / math.sqrt(75)
    assert abs(V.apd(s) - 0.1) < 1e-9


def test_resume_reproduces_an_uninterrupted_run(tiny_dataset, tmp_path):
    over = {"epoch_size": 64, "batch": 32}
    a = T.train("pose", tiny_dataset, tmp_path / "a", 2, seed=3, overrides=over, log=lambda *_: None)
    T.train("pose", tiny_dataset, tmp_path / "b", 1, seed=3, overrides=over, log=lambda *_: None)
    b = T.train("pose", tiny_dataset, tmp_path / "b", 2, seed=3, resume=True, log=lambda *_: None)
    assert a["epoch"] == b["epoch"] == 2
    assert abs(a["train_loss"] - b["train_loss"]) < 1e-6 and abs(a["val_loss"] - b["val_loss"]) < 1e-6
    lines = (tmp_path / "b" / "pose" / "log.csv").read_text().strip().splitlines()
    assert len(lines) == 3  # header + 2 epochs


def test_path_refiner_residual_vanishes_at_the_piece_ends_and_its_pairs_are_canonical(tiny_dataset):
    from scenewalk_training.models import PathRefiner, PathRefinerExport

    ds = D.Dataset(tiny_dataset)
    path, walked = D.walking_paths(ds, "train", 5, 0.0)
    assert len(path) > 0 and path.shape[1:] == (60, 4) and walked.shape[1:] == (60, 2)
    # The planned line ends where the walk ends, and the walk starts at the canonical origin facing +Z.
    assert torch.allclose(path[:, -1, :2], walked[:, -1], atol=1e-5)
    m = PathRefiner(basis=4)
    torch.nn.init.normal_(m.out.weight, std=0.5)
    refined = PathRefinerExport(m)(torch.randn(len(path), m.latent), path)
    assert torch.allclose(refined[:, -1], path[:, -1, :2], atol=1e-5), "the residual must vanish at frame 60"
    assert (refined - path[..., :2]).abs().max() > 1e-3, "a non-zero decoder must move the path"
    # An untrained (zero-initialised) refiner returns the planned path.
    assert torch.equal(PathRefinerExport(PathRefiner())(torch.randn(len(path), 32), path), path[..., :2])


def test_synthesizer_residual_moves_the_upper_body_only_and_vanishes_at_the_chunk_ends(tiny_dataset):
    from scenewalk_training.models import MotionSynthesizer, MotionSynthesizerExport
    from scenewalk_training.models.synthesizer import UPPER_DIMS

    ds = D.Dataset(tiny_dataset)
    base, real = D.synth_pairs(ds, "train")
    assert len(base) > 0 and base.shape == real.shape and base.shape[1:] == (60, 153)
    m = MotionSynthesizer(basis=4, hidden=32)
    torch.nn.init.normal_(m.out.weight, std=0.5)
    res = MotionSynthesizerExport(m)(torch.randn(len(base), m.latent), base)
    assert res.shape == (len(base), 60, len(UPPER_DIMS))
    assert res[:, -1].abs().max() < 1e-5, "the residual must vanish at frame 60"
    assert res.abs().max() > 1e-3, "a non-zero decoder must move the upper body"
    # The normalised residual is bounded, whatever the input.
    assert (res / m.res_std).abs().max() <= 4.0 + 1e-5
    # Only network joints from LowerBack (11) up are moved.
    assert min(UPPER_DIMS) == 11 * 6 and max(UPPER_DIMS) == 24 * 6 + 5
    # An untrained (zero-initialised) synthesizer returns the base.
    untrained = MotionSynthesizerExport(MotionSynthesizer(hidden=32))(torch.randn(len(base), 32), base)
    assert torch.equal(untrained, torch.zeros_like(res))


def test_the_fitted_prior_matches_an_aggregate_posterior_living_in_two_dimensions():
    from scenewalk_training.models import PathRefiner, PathRefinerExport
    from scenewalk_training.models.common import FittedPrior

    g = torch.Generator().manual_seed(0)
    # Posteriors whose means spread one 2-d code over all 32 dimensions, as the trained residual CVAEs'
    # did: N(0, I) draws reach little of it.
    code = torch.randn(20000, 2, generator=g) * torch.tensor([2.0, 1.0])
    mix = torch.randn(2, 32, generator=g) / 32**0.5
    mu, logvar = 0.3 + code @ mix, torch.full((20000, 32), math.log(0.04))
    prior = FittedPrior(32)
    eps = torch.randn(50000, 32, generator=g)
    assert torch.equal(prior(eps), eps), "identity until fitted"
    prior.fit(mu, logvar)
    z = prior(eps)
    want = torch.cov(mu.T) + 0.04 * torch.eye(32)
    assert (z.mean(0) - mu.mean(0)).abs().max() < 0.03
    assert (torch.cov(z.T) - want).abs().max() < 0.05
    # The export maps its N(0, I) input through the model's prior.
    m = PathRefiner(basis=4)
    torch.nn.init.normal_(m.out.weight, std=0.5)
    path = torch.randn(4, 60, 4, generator=g)
    e = torch.randn(4, 32, generator=g)
    before = PathRefinerExport(m)(e, path)
    m.prior.fit(mu, logvar)
    assert torch.allclose(PathRefinerExport(m)(e, path), path[..., :2] + m.decode(m.prior(e), m.condition(path)))
    assert not torch.allclose(PathRefinerExport(m)(e, path), before)


def test_a_dataset_with_contexts_from_the_runtime_disc_is_refused(tmp_path):
    from scenewalk_training import synthetic

    root = synthetic.write(tmp_path / "dataset")
    T.PlaceTask(D.Dataset(root), T.make_config("place", {}), None)
    pts = np.load(root / "interaction" / "place_points.npy")
    # Every point within 1.45 m of the root, as the run-time disc stored them.
    pts[..., [0, 2]] = np.clip(pts[..., [0, 2]], -1.0, 1.0)
    np.save(root / "interaction" / "place_points.npy", pts)
    with pytest.raises(ValueError, match="build it again"):
        T.PlaceTask(D.Dataset(root), T.make_config("place", {}), None)
