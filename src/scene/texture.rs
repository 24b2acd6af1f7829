//! The mean colour of each image of a glTF file, so that a material coloured only by its base colour
//! texture is drawn in that colour rather than white (the renderer draws one colour per mesh).

use super::import::ExternalLoader;

/// Per image of the file: its mean colour, linear RGB (base colour textures are sRGB), or `None`
/// where it cannot be read or decoded (the mesh keeps its factor alone).
pub fn image_means(gltf: &gltf::Gltf, buffers: &[Vec<u8>], external: &ExternalLoader<'_>) -> Vec<Option<[f32; 3]>> {
    gltf.images().map(|image| encoded(&image, buffers, external).and_then(|b| mean_colour(&b))).collect()
}

fn encoded(image: &gltf::Image<'_>, buffers: &[Vec<u8>], external: &ExternalLoader<'_>) -> Option<Vec<u8>> {
    match image.source() {
        gltf::image::Source::View { view, .. } => {
            let data = buffers.get(view.buffer().index())?;
            Some(data.get(view.offset()..view.offset().checked_add(view.length())?)?.to_vec())
        }
        gltf::image::Source::Uri { uri, .. } => super::import::uri_bytes(uri, external).ok(),
    }
}

/// Mean linear colour of an encoded image, over at most about 64k of its pixels.
fn mean_colour(bytes: &[u8]) -> Option<[f32; 3]> {
    let rgb = image::load_from_memory(bytes).ok()?.to_rgb8();
    let stride = ((rgb.width() as usize * rgb.height() as usize) / 65_536).max(1);
    let linear = |c: u8| {
        let c = c as f32 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    let (mut sum, mut n) = ([0.0f32; 3], 0usize);
    for p in rgb.pixels().step_by(stride) {
        for k in 0..3 {
            sum[k] += linear(p[k]);
        }
        n += 1;
    }
    (n > 0).then(|| sum.map(|s| s / n as f32))
}
