//! Orbit camera: yaw/pitch/distance around a target, pan in the view plane, zoom toward the target.

use glam::{
    Mat4, Vec2, Vec3,
    camera::rh::{proj::directx::perspective, view::look_at_mat4},
};

use crate::scene::Aabb;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    pub target: Vec3,
    /// Radians about +Y.
    pub yaw: f32,
    /// Radians above the horizon.
    pub pitch: f32,
    pub distance: f32,
    pub fov_y: f32,
}

impl OrbitCamera {
    /// A three-quarter view that shows all of `bounds`.
    pub fn framing(bounds: Aabb) -> OrbitCamera {
        let mut c = OrbitCamera { target: Vec3::ZERO, yaw: 0.6, pitch: 0.75, distance: 5.0, fov_y: 45f32.to_radians() };
        c.frame(bounds);
        c
    }

    /// Keep the direction, move the target to the box centre and back off until it fits.
    pub fn frame(&mut self, bounds: Aabb) {
        if bounds.is_empty() {
            return;
        }
        self.target = bounds.center();
        let radius = bounds.size().length() * 0.5;
        self.distance = (radius / (self.fov_y * 0.5).sin()).max(0.5);
    }

    pub fn eye(&self) -> Vec3 {
        let dir = Vec3::new(self.pitch.cos() * self.yaw.sin(), self.pitch.sin(), self.pitch.cos() * self.yaw.cos());
        self.target + dir * self.distance
    }

    pub fn view(&self) -> Mat4 {
        look_at_mat4(self.eye(), self.target, Vec3::Y)
    }

    pub fn projection(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 0.01).clamp(0.01, 0.5);
        perspective(self.fov_y, aspect.max(1e-3), near, self.distance * 10.0 + 50.0)
    }

    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Drag in pixels of a viewport `height` pixels tall.
    pub fn orbit(&mut self, drag: Vec2) {
        self.yaw -= drag.x * 0.008;
        self.pitch = (self.pitch + drag.y * 0.008).clamp(-1.45, 1.55);
    }

    pub fn pan(&mut self, drag: Vec2, height: f32) {
        let view = self.view();
        let right = view.row(0).truncate();
        let up = view.row(1).truncate();
        let per_pixel = 2.0 * self.distance * (self.fov_y * 0.5).tan() / height.max(1.0);
        self.target += (-right * drag.x + up * drag.y) * per_pixel;
    }

    /// Positive `steps` zooms in.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * (-steps * 0.1).exp()).clamp(0.2, 200.0);
    }

    /// World-space ray through a pixel (`uv` in 0..1, y down).
    pub fn ray(&self, uv: Vec2, aspect: f32) -> (Vec3, Vec3) {
        let inv = self.view_proj(aspect).inverse();
        let ndc = Vec2::new(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
        let near = inv.project_point3(ndc.extend(0.0));
        let far = inv.project_point3(ndc.extend(1.0));
        (near, (far - near).normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_hits_the_target() {
        let c = OrbitCamera { target: Vec3::new(1.0, 0.5, -2.0), yaw: 0.3, pitch: 0.4, distance: 6.0, fov_y: 0.8 };
        let (o, d) = c.ray(Vec2::splat(0.5), 1.5);
        let closest = o + d * (c.target - o).dot(d);
        assert!((closest - c.target).length() < 1e-3);
    }

    #[test]
    fn framing_fits_the_box() {
        let b = Aabb { min: Vec3::new(-5.0, 0.0, -3.0), max: Vec3::new(5.0, 2.6, 3.0) };
        let c = OrbitCamera::framing(b);
        let vp = c.view_proj(1.0);
        for corner in [b.min, b.max, Vec3::new(b.min.x, b.max.y, b.max.z)] {
            let p = vp.project_point3(corner);
            assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0, "{corner} off screen: {p}");
        }
    }
}
