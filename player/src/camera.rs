//! Orbit camera framing the model's bounds.

use glam::{Mat4, Vec3};

/// An orbit camera: looks at `target` from `distance` along the direction given by yaw/pitch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Point looked at.
    pub target: Vec3,
    /// Rotation about +Y, radians.
    pub yaw: f32,
    /// Elevation, radians (clamped short of the poles).
    pub pitch: f32,
    /// Distance from the target.
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Radius of the framed bounds (sets near/far planes and pan speed).
    pub radius: f32,
}

impl Camera {
    /// Frames bounds `(min, max)` from direction `view` (target to eye; any length).
    pub fn framing(bounds: (Vec3, Vec3), view: Vec3) -> Camera {
        let target = (bounds.0 + bounds.1) * 0.5;
        let radius = ((bounds.1 - bounds.0).length() * 0.5).max(1e-4);
        let fov_y = 40f32.to_radians();
        let d = view.normalize_or(Vec3::Z);
        Camera {
            target,
            yaw: d.x.atan2(d.z),
            pitch: d.y.clamp(-1.0, 1.0).asin(),
            // The bounding sphere fits the vertical field of view with a small margin.
            distance: radius / (fov_y * 0.5).sin() * 1.05,
            fov_y,
            radius,
        }
    }

    /// The same camera `factor` times as far from its target (the framing distance times
    /// `factor` for a framed camera: `--zoom`).
    pub fn zoomed(mut self, factor: f32) -> Camera {
        self.distance *= factor;
        self
    }

    /// Eye position.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + Vec3::new(sy * cp, sp, cy * cp) * self.distance
    }

    /// View matrix (right-handed, +Y up).
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y)
    }

    /// Projection for wgpu's 0..1 depth range.
    pub fn proj(&self, aspect: f32) -> Mat4 {
        let near = (self.distance - self.radius * 1.5).max(self.radius * 0.01);
        let far = self.distance + self.radius * 1.5;
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect, near, far)
    }

    /// Orbit by pixel deltas.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.01;
        self.pitch = (self.pitch + dy * 0.01).clamp(-1.55, 1.55);
    }

    /// Zoom by wheel steps (positive = closer).
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).max(self.radius * 0.05);
    }

    /// Pan by pixel deltas in a viewport of `height` pixels.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let v = self.view();
        let right = Vec3::new(v.x_axis.x, v.y_axis.x, v.z_axis.x);
        let up = Vec3::new(v.x_axis.y, v.y_axis.y, v.z_axis.y);
        let scale = 2.0 * self.distance * (self.fov_y * 0.5).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * scale;
    }
}
