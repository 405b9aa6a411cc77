//! Cameras: the pinhole camera of DESIGN §3 and the seed's spherical camera.

use glam::{Vec2, Vec3};
use rand::Rng;
use rand::distr::Distribution;

use crate::error::{Result, invalid};
use crate::ray::Ray;

/// A pinhole camera, exactly as DESIGN §3 defines it (and as Mitsuba 3's
/// `perspective` sensor with `fov_axis = "y"` and `look_at`):
/// `forward = normalize(target − eye)`, `right = normalize(forward × up)`,
/// `true_up = right × forward`; pixel `(i, j)` (column `i` to the right, row
/// `j = 0` at the top) at image position `(x, y) = (i + 0.5, j + 0.5)` looks
/// along `forward + (2x/W − 1) tan(fov/2) (W/H) right + (1 − 2y/H) tan(fov/2) true_up`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    true_up: Vec3,
    tan_half: f32,
    width: u32,
    height: u32,
}

impl PinholeCamera {
    /// A camera at `eye` looking at `target`; `fov_y_deg` is the full
    /// vertical field of view in degrees.
    ///
    /// # Errors
    /// [`crate::SceneError::InvalidParameter`] (parameters named as in the
    /// scene file, `camera.…`) for non-finite vectors, `eye == target`, `up`
    /// parallel to the view direction, a field of view outside `(0, 180)`, or
    /// a zero image size.
    pub fn new(eye: Vec3, target: Vec3, up: Vec3, fov_y_deg: f32, width: u32, height: u32) -> Result<Self> {
        for (name, v) in [("camera.eye", eye), ("camera.target", target), ("camera.up", up)] {
            if !v.is_finite() {
                return Err(invalid(name, format!("{:?}", v.to_array()), "must be finite"));
            }
        }
        let forward = (target - eye).try_normalize().ok_or_else(|| {
            invalid("camera.target", format!("{:?}", target.to_array()), "must differ from camera.eye")
        })?;
        let right = forward.cross(up).try_normalize().filter(|r| r.is_finite()).ok_or_else(|| {
            invalid("camera.up", format!("{:?}", up.to_array()), "must not be zero or parallel to the view direction")
        })?;
        if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
            return Err(invalid("camera.fov_y_deg", fov_y_deg, "must lie in (0, 180) degrees"));
        }
        if width == 0 || height == 0 {
            return Err(invalid("camera.width/height", format!("{width}x{height}"), "must be at least 1x1"));
        }
        let true_up = right.cross(forward);
        Ok(Self { eye, forward, right, true_up, tan_half: (fov_y_deg.to_radians() * 0.5).tan(), width, height })
    }

    /// The same camera with another image size (the field of view stays
    /// vertical).
    ///
    /// # Errors
    /// [`crate::SceneError::InvalidParameter`] for a zero size.
    pub fn with_size(mut self, width: u32, height: u32) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(invalid("camera.width/height", format!("{width}x{height}"), "must be at least 1x1"));
        }
        self.width = width;
        self.height = height;
        Ok(self)
    }

    /// Image width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The eye position.
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// The ray through image position `xy` (pixels, `(0, 0)` the top-left
    /// corner, `(W, H)` the bottom-right); its direction has unit length.
    #[inline]
    #[must_use]
    pub fn ray(&self, xy: Vec2) -> Ray {
        let (w, h) = (self.width as f32, self.height as f32);
        let sx = (2.0 * xy.x / w - 1.0) * self.tan_half * (w / h);
        let sy = (1.0 - 2.0 * xy.y / h) * self.tan_half;
        Ray::new(self.eye, (self.forward + sx * self.right + sy * self.true_up).normalize())
    }

    /// Inverse of [`PinholeCamera::ray`]: the image position a direction
    /// from the eye projects to, `None` for directions not in front of the
    /// camera.
    #[must_use]
    pub fn project(&self, dir: Vec3) -> Option<Vec2> {
        let z = dir.dot(self.forward);
        if z.is_nan() || z <= 0.0 {
            return None;
        }
        let (w, h) = (self.width as f32, self.height as f32);
        let sx = dir.dot(self.right) / z;
        let sy = dir.dot(self.true_up) / z;
        Some(Vec2::new((sx / (self.tan_half * (w / h)) + 1.0) * w * 0.5, (1.0 - sy / self.tan_half) * h * 0.5))
    }
}

/// The spherical camera of the seed (§2.1): rays leave a point in directions
/// drawn from a distribution on the unit sphere (uniform: Marsaglia, Cook or
/// Muller, from `rrf-sampling`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphericalCamera {
    /// Where the rays start.
    pub position: Vec3,
}

impl SphericalCamera {
    /// A ray from the camera in a direction drawn from `directions`.
    #[inline]
    pub fn ray<D: Distribution<Vec3> + ?Sized, R: Rng + ?Sized>(&self, directions: &D, rng: &mut R) -> Ray {
        Ray::new(self.position, directions.sample(rng))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cornell() -> PinholeCamera {
        PinholeCamera::new(Vec3::new(0.0, 0.0, 3.9), Vec3::ZERO, Vec3::Y, 39.3077, 96, 64).unwrap()
    }

    #[test]
    fn centre_and_corners_follow_design_section_3() {
        let c = cornell();
        let centre = c.ray(Vec2::new(48.0, 32.0));
        assert!((centre.dir - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        // Top-left corner: left (−x) and up (+y) by the half-angles.
        let t = (39.3077f32.to_radians() / 2.0).tan();
        let tl = c.ray(Vec2::ZERO).dir;
        let expected = Vec3::new(-t * 96.0 / 64.0, t, -1.0).normalize();
        assert!((tl - expected).length() < 1e-6, "{tl} vs {expected}");
        // Pixel (i, j) centre convention.
        let p = c.ray(Vec2::new(10.5, 3.5)).dir;
        let e = Vec3::new((2.0 * 10.5 / 96.0 - 1.0) * t * 1.5, (1.0 - 2.0 * 3.5 / 64.0) * t, -1.0).normalize();
        assert!((p - e).length() < 1e-6);
    }

    proptest! {
        #[test]
        fn project_inverts_ray(x in 0.0f32..96.0, y in 0.0f32..64.0) {
            let c = cornell();
            let back = c.project(c.ray(Vec2::new(x, y)).dir).unwrap();
            prop_assert!((back - Vec2::new(x, y)).abs().max_element() < 1e-3);
        }
    }

    #[test]
    fn bad_cameras_are_rejected_with_the_parameter() {
        let e = PinholeCamera::new(Vec3::ZERO, Vec3::ZERO, Vec3::Y, 40.0, 8, 8).unwrap_err();
        assert!(e.to_string().contains("camera.target"), "{e}");
        let e = PinholeCamera::new(Vec3::Z, Vec3::ZERO, Vec3::Z, 40.0, 8, 8).unwrap_err();
        assert!(e.to_string().contains("camera.up"), "{e}");
        let e = PinholeCamera::new(Vec3::Z, Vec3::ZERO, Vec3::Y, 180.0, 8, 8).unwrap_err();
        assert!(e.to_string().contains("camera.fov_y_deg"), "{e}");
        assert!(PinholeCamera::new(Vec3::Z, Vec3::ZERO, Vec3::Y, f32::NAN, 8, 8).is_err());
        assert!(PinholeCamera::new(Vec3::Z, Vec3::ZERO, Vec3::Y, 40.0, 0, 8).is_err());
        assert!(PinholeCamera::new(Vec3::new(f32::NAN, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 40.0, 8, 8).is_err());
    }
}
