//! Resampling a source clip to another frame rate (translations lerped, rotations slerped).

use super::source::SourceClip;

/// `clip` at `fps`, from its first frame to its last (the last sample at or before the end).
pub fn resample(clip: &SourceClip, fps: f32) -> SourceClip {
    let n = clip.frame_count();
    if n < 2 || (clip.fps - fps).abs() < 1e-3 {
        return SourceClip { fps, ..clip.clone() };
    }
    let last = (n - 1) as f32 / clip.fps;
    let count = (last * fps + 1e-4).floor() as usize + 1;
    let mut translations = Vec::with_capacity(count);
    let mut rotations = Vec::with_capacity(count);
    for k in 0..count {
        let t = k as f32 / fps * clip.fps;
        let i = (t.floor() as usize).min(n - 2);
        let w = (t - i as f32).clamp(0.0, 1.0);
        let (ta, tb) = (&clip.translations[i], &clip.translations[i + 1]);
        let (ra, rb) = (&clip.rotations[i], &clip.rotations[i + 1]);
        translations.push(ta.iter().zip(tb).map(|(a, b)| a.lerp(*b, w)).collect());
        rotations.push(ra.iter().zip(rb).map(|(a, b)| a.slerp(*b, w).normalize()).collect());
    }
    SourceClip { fps, translations, rotations, ..clip.clone() }
}
