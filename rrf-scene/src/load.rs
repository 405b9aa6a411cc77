//! Reading a scene file of either format: the JSON scene file of
//! [`crate::scene_file`] or a Mitsuba 3 XML file ([`crate::mitsuba`]).

use std::path::Path;

use crate::error::Result;
use crate::mitsuba;
use crate::scene_file::SceneFile;

impl SceneFile {
    /// Reads a scene file and the OBJ/MTL files it names (paths relative to
    /// the scene file). A path ending in `.xml` is a Mitsuba 3 scene file,
    /// read by [`crate::mitsuba::load`] (with its sidecar `NAME.rrf.json`);
    /// any other is the JSON scene file below.
    ///
    /// The format (DESIGN §4), every key but `materials` required and
    /// unknown keys rejected:
    /// ```json
    /// { "obj": "cornell.obj",
    ///   "lights": [ { "position": [0.2, 0.55, 0.1], "intensity": [10, 10, 10] } ],
    ///   "camera": { "eye": [0, 0, 3.9], "target": [0, 0, 0], "up": [0, 1, 0],
    ///               "fov_y_deg": 39.3077, "width": 96, "height": 96 },
    ///   "light_region":  { "min": [-0.8, -0.8, -0.8], "max": [0.8, 0.8, 0.8] },
    ///   "camera_region": { "min": [-0.8, -0.8, 0.0], "max": [0.8, 0.8, 0.8] },
    ///   "materials": { "white": { "type": "burley_ggx", "specular": [0.04, 0.04, 0.04],
    ///                             "roughness": 0.3 } } }
    /// ```
    /// Each MTL material is `lambert` with albedo `Kd` unless `materials`
    /// says otherwise; a `materials` entry's `albedo` defaults to `Kd`.
    ///
    /// # Errors
    /// [`crate::SceneError::Io`], [`crate::SceneError::Json`] (with line and column),
    /// the OBJ errors of [`crate::load_obj`], [`crate::SceneError::UnknownMaterial`]
    /// for a `materials` entry no MTL file defines, and
    /// [`crate::SceneError::InvalidParameter`] naming the JSON path of a value out
    /// of range; for a `.xml` file, the errors of [`crate::mitsuba::load`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::load_with(path, false)
    }

    /// [`SceneFile::load`]; for a Mitsuba file with `approximate` true, a
    /// BSDF outside the supported subset becomes a diffuse one, listed in
    /// [`SceneFile::substitutions`] ([`crate::mitsuba::load_with`]). JSON
    /// scene files ignore `approximate`.
    ///
    /// # Errors
    /// As [`SceneFile::load`].
    pub fn load_with(path: impl AsRef<Path>, approximate: bool) -> Result<Self> {
        let path = path.as_ref();
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("xml")) {
            mitsuba::load_with(path, approximate)
        } else {
            Self::load_json(path)
        }
    }
}
