//! Textures, one-sided materials and `--approximate` in Mitsuba scene
//! files: the texture-coordinate conventions of OBJ, PLY and rectangle
//! shapes, the PNG/JPEG/EXR readers, the errors, and the RRF parameters
//! taken at the hit point.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::{SENSOR, SIDECAR, temp_dir};
use glam::{Vec2, Vec3};
use rrf_core::PointLight;
use rrf_scene::{
    Image, Ray, SceneError, SceneFile, Texture, TextureFilter, WrapMode, direct_light, mitsuba, srgb_to_linear,
};

fn scenes() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

fn write(name: &str, body: &str) -> PathBuf {
    let dir = temp_dir("textures", name);
    let xml = format!("<scene version=\"3.0.0\">\n  {SENSOR}\n{body}\n</scene>\n");
    fs::write(dir.join("s.xml"), xml).unwrap();
    fs::write(dir.join("s.rrf.json"), SIDECAR).unwrap();
    dir.join("s.xml")
}

/// A 4×2 image of distinct linear colours (rows from the top), as EXR.
fn write_exr_texture(dir: &Path) -> Vec<Vec3> {
    let texels: Vec<Vec3> =
        (0..8).map(|k| Vec3::new(0.1 + 0.1 * (k % 4) as f32, 0.2 + 0.5 * (k / 4) as f32, 0.05 * k as f32)).collect();
    Image::from_pixels(4, 2, texels.clone()).unwrap().write_exr(dir.join("t.exr")).unwrap();
    texels
}

/// The surface point straight below `(x, y)` seen from `z = 5`.
fn hit_from_above(f: &SceneFile, x: f32, y: f32) -> rrf_scene::SurfacePoint {
    f.scene.intersect(&Ray::new(Vec3::new(x, y, 5.0), -Vec3::Z)).expect("a hit")
}

#[test]
fn the_textured_cornell_floor_reads_its_checker_as_mitsuba_does() {
    let f = SceneFile::load(scenes().join("cornell-textured/scene.xml")).unwrap();
    let light = srgb_to_linear(230.0 / 255.0);
    let dark = Vec3::new(40.0, 60.0, 140.0).map(|c| srgb_to_linear(c / 255.0));
    let floor = f.scene.objects().iter().position(|o| o == "floor").unwrap() as u32;
    let mut seen = [0; 2];
    // Texel centres of the 64×64 image, which the floor's coordinates
    // (u, v) = (x + 1, z) in Mitsuba's convention repeat twice.
    for (col, row) in [(3, 3), (11, 3), (3, 11), (11, 11), (20, 45), (40, 8), (60, 2), (33, 61)] {
        let (u, v) = ((col as f32 + 0.5) / 64.0, (row as f32 + 0.5) / 64.0);
        for (du, dv) in [(0.0, 0.0), (1.0, 0.0), (0.0, -1.0)] {
            let (x, z) = (u + du - 1.0, v + dv);
            let Some(sp) = f.scene.intersect(&Ray::new(Vec3::new(x, -0.99, z), -Vec3::Y)) else { continue };
            assert_eq!(sp.object, floor);
            let want = if (col / 8 + row / 8) % 2 == 0 { Vec3::splat(light) } else { dark };
            let a = Vec3::from_slice(&f.scene.params_at(&sp).unwrap());
            assert!((a - want).abs().max_element() < 1e-5, "texel ({col}, {row}) at x {x} z {z}: {a} vs {want}");
            let bsdf = f.scene.bsdf_at(&sp).unwrap();
            assert_eq!(bsdf.params(), f.scene.params_at(&sp).unwrap(), "the BRDF reflects with the same albedo");
            seen[usize::from(want == dark)] += 1;
        }
    }
    assert!(seen[0] >= 4 && seen[1] >= 4, "both colours tested: {seen:?}");
}

#[test]
fn rectangles_and_ply_meshes_carry_mitsubas_texture_coordinates() {
    let dir = temp_dir("textures", "coords");
    let texels = write_exr_texture(&dir);
    // A PLY square over [0, 2]² with (u, v) = (x/2, y/2), not flipped.
    fs::write(
        dir.join("q.ply"),
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         property float u\nproperty float v\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n\
         0 0 0 0 0\n2 0 0 1 0\n2 2 0 1 1\n0 2 0 0 1\n3 0 1 2\n3 0 2 3\n",
    )
    .unwrap();
    let tex = r#"<texture name="reflectance" type="bitmap"><string name="filename" value="t.exr"/><string name="filter_type" value="nearest"/></texture>"#;
    let xml = format!(
        r#"<shape type="ply"><string name="filename" value="q.ply"/><bsdf type="diffuse">{tex}</bsdf></shape>
        <shape type="rectangle"><transform name="to_world"><translate x="-3" y="1" z="0"/></transform><bsdf type="diffuse">{tex}</bsdf></shape>"#
    );
    fs::write(dir.join("s.xml"), format!("<scene version=\"3.0.0\">\n  {SENSOR}\n{xml}\n</scene>\n")).unwrap();
    fs::write(dir.join("s.rrf.json"), SIDECAR).unwrap();
    let f = SceneFile::load(dir.join("s.xml")).unwrap();
    let texel = |u: f32, v: f32| texels[(v * 2.0).floor() as usize * 4 + (u * 4.0).floor() as usize];
    for (u, v) in [(0.1, 0.1), (0.9, 0.2), (0.3, 0.7), (0.6, 0.95)] {
        // PLY: (x, y) = 2 (u, v).
        let sp = hit_from_above(&f, 2.0 * u, 2.0 * v);
        assert!((sp.uv - Vec2::new(u, v)).length() < 1e-5, "ply uv {}", sp.uv);
        assert_eq!(Vec3::from_slice(&f.scene.params_at(&sp).unwrap()), texel(u, v));
        // Rectangle [-1, 1]² moved to x − 3, y + 1: uv = ((x + 1)/2, (y + 1)/2).
        let sp = hit_from_above(&f, 2.0 * u - 1.0 - 3.0, 2.0 * v - 1.0 + 1.0);
        assert!((sp.uv - Vec2::new(u, v)).length() < 1e-5, "rectangle uv {}", sp.uv);
        assert_eq!(Vec3::from_slice(&f.scene.params_at(&sp).unwrap()), texel(u, v));
    }
}

#[test]
fn png_jpeg_and_exr_images_are_read_linear() {
    let dir = temp_dir("textures", "formats");
    // PNG: write_png sRGB-encodes linear values; reading decodes them back
    // to within the 8-bit step.
    let linear = vec![Vec3::new(0.02, 0.2, 0.9), Vec3::new(0.5, 0.01, 0.3)];
    Image::from_pixels(2, 1, linear.clone()).unwrap().write_png(dir.join("t.png"), 1.0).unwrap();
    let t = Texture::load(&dir.join("t.png"), false, WrapMode::Clamp, TextureFilter::Nearest).unwrap();
    for (k, want) in linear.iter().enumerate() {
        let got = t.eval(Vec2::new((k as f32 + 0.5) / 2.0, 0.5));
        assert!((got - *want).abs().max_element() < 0.004, "{got} vs {want}");
    }
    // raw: the 8-bit values as they are (0.9 linear is 0.9546 encoded, 243).
    let raw = Texture::load(&dir.join("t.png"), true, WrapMode::Clamp, TextureFilter::Nearest).unwrap();
    assert!((raw.eval(Vec2::new(0.25, 0.5)).z - 243.0 / 255.0).abs() < 1e-6, "{}", raw.eval(Vec2::splat(0.25)));
    // JPEG: two flat 16×16 squares of sRGB (200, 60, 30) and (20, 90, 220).
    let jpeg = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/two-squares.jpg");
    let t = Texture::load(&jpeg, false, WrapMode::Repeat, TextureFilter::Bilinear).unwrap();
    assert_eq!((t.width(), t.height()), (32, 16));
    for (u, srgb) in [(0.2, [200.0, 60.0, 30.0]), (0.8, [20.0, 90.0, 220.0])] {
        let want = Vec3::from_array(srgb).map(|c| srgb_to_linear(c / 255.0));
        let got = t.eval(Vec2::new(u, 0.5));
        assert!((got - want).abs().max_element() < 0.01, "{got} vs {want}");
    }
    // EXR: exact.
    let texels = write_exr_texture(&dir);
    let t = Texture::load(&dir.join("t.exr"), false, WrapMode::Repeat, TextureFilter::Nearest).unwrap();
    assert_eq!(t.texels(), texels.as_slice());
    // Unknown extensions and missing files name the file.
    fs::write(dir.join("t.tga"), b"x").unwrap();
    let e = Texture::load(&dir.join("t.tga"), false, WrapMode::Repeat, TextureFilter::Bilinear).unwrap_err();
    assert!(e.to_string().contains("t.tga") && e.to_string().contains(".png"), "{e}");
    let e = Texture::load(&dir.join("gone.exr"), false, WrapMode::Repeat, TextureFilter::Bilinear).unwrap_err();
    assert!(matches!(e, SceneError::Io { .. }) && e.to_string().contains("gone.exr"), "{e}");
    fs::write(dir.join("bad.png"), b"not a png").unwrap();
    let e = Texture::load(&dir.join("bad.png"), false, WrapMode::Repeat, TextureFilter::Bilinear).unwrap_err();
    assert!(matches!(e, SceneError::Image { .. }) && e.to_string().contains("bad.png"), "{e}");
}

#[test]
fn texture_errors_name_the_element_and_the_place() {
    let dir = temp_dir("textures", "errors");
    Image::from_pixels(2, 1, vec![Vec3::splat(0.5), Vec3::new(0.2, 1.5, 0.1)])
        .unwrap()
        .write_exr(dir.join("hot.exr"))
        .unwrap();
    let cases = [
        (
            r#"<shape type="rectangle"><bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="missing.png"/></texture></bsdf></shape>"#,
            "missing.png",
        ),
        (
            &format!(
                r#"<shape type="rectangle"><bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="{}"/></texture></bsdf></shape>"#,
                dir.join("hot.exr").display()
            ),
            "texel (1, 0)",
        ),
        (
            r#"<shape type="cube"><bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="x.png"/><string name="wrap_mode" value="tile"/></texture></bsdf></shape>"#,
            "wrap_mode \"tile\"",
        ),
        (
            r#"<shape type="rectangle"><bsdf type="diffuse"><ref name="reflectance" id="nope"/></bsdf></shape>"#,
            "no texture with id \"nope\"",
        ),
    ];
    for (k, (body, words)) in cases.iter().enumerate() {
        let p = write(&format!("e{k}"), body);
        let e = SceneFile::load(&p).unwrap_err();
        assert!(matches!(e, SceneError::Xml { line: 7, .. }), "{e}");
        assert!(e.to_string().contains(words), "{words:?} not in {e}");
    }
    // A texture on a shape without texture coordinates.
    write_exr_texture(&dir);
    let p = write(
        "cube",
        &format!(
            r#"<shape type="cube"><bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="{}"/></texture></bsdf></shape>"#,
            dir.join("t.exr").display()
        ),
    );
    let e = SceneFile::load(&p).unwrap_err();
    assert!(e.to_string().contains("textures on a cube are not supported"), "{e}");
}

#[test]
fn one_sided_diffuse_is_black_from_behind_and_twosided_is_not() {
    // Two rectangles facing +z at z = 0: x < 0 one-sided, x > 0 two-sided;
    // and one shape without a bsdf (Mitsuba's default, one-sided 0.5).
    let p = write(
        "sides",
        r#"<shape type="rectangle"><transform name="to_world"><translate x="-1.5"/></transform><bsdf type="diffuse"/></shape>
           <shape type="rectangle"><transform name="to_world"><translate x="1.5"/></transform><bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>
           <shape type="rectangle"><transform name="to_world"><translate y="3"/></transform></shape>"#,
    );
    let f = SceneFile::load(&p).unwrap();
    let up = [PointLight { position: Vec3::new(0.0, 0.0, 2.0), intensity: Vec3::splat(5.0) }];
    let down = [PointLight { position: Vec3::new(0.0, 0.0, -2.0), intensity: Vec3::splat(5.0) }];
    for (x, y, two_sided) in [(-1.5, 0.0, false), (1.5, 0.0, true), (0.0, 3.0, false)] {
        let front = f.scene.intersect(&Ray::new(Vec3::new(x, y, 3.0), -Vec3::Z)).unwrap();
        let back = f.scene.intersect(&Ray::new(Vec3::new(x, y, -3.0), Vec3::Z)).unwrap();
        assert!(front.shading_front && !back.shading_front);
        assert_eq!(f.scene.bsdf_at(&back).is_some(), two_sided, "x {x} y {y}");
        assert!(f.scene.bsdf_at(&front).is_some());
        assert!(direct_light(&f.scene, &front, Vec3::Z, &up).x > 0.0);
        assert_eq!(direct_light(&f.scene, &back, -Vec3::Z, &down).x > 0.0, two_sided, "x {x} y {y}");
        assert_eq!(f.scene.params_at(&front).unwrap(), [0.5; 3]);
    }
}

#[test]
fn approximate_replaces_unsupported_bsdfs_by_their_nearest_colour_and_lists_them() {
    let body = r#"<bsdf type="roughplastic" id="rp"><rgb name="diffuse_reflectance" value="0.2, 0.4, 0.6"/></bsdf>
  <bsdf type="blendbsdf" id="mix"><float name="weight" value="0.5"/><bsdf type="conductor"/><bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.9"/></bsdf></bsdf>
  <shape type="rectangle"><ref id="rp"/></shape>
  <shape type="cube"><transform name="to_world"><translate z="-4"/></transform><ref id="mix"/></shape>
  <shape type="disk"><transform name="to_world"><translate x="5"/></transform><bsdf type="dielectric"/></shape>"#;
    let p = write("approx", body);
    let e = SceneFile::load(&p).unwrap_err();
    assert!(e.to_string().contains("line 7") && e.to_string().contains("--approximate"), "{e}");
    let f = mitsuba::load_with(&p, true).unwrap();
    let s = &f.substitutions;
    assert_eq!(s.len(), 3, "{s:?}");
    assert_eq!((s[0].line, s[0].plugin.as_str(), s[0].albedo), (7, "roughplastic", Vec3::new(0.2, 0.4, 0.6)));
    assert_eq!((s[1].line, s[1].plugin.as_str(), s[1].albedo), (8, "blendbsdf", Vec3::splat(0.9)));
    assert_eq!((s[2].line, s[2].plugin.as_str(), s[2].albedo), (11, "dielectric", Vec3::splat(0.5)));
    assert!(
        s[0].to_string().contains("<bsdf type=\"roughplastic\" id=\"rp\"> replaced by a two-sided diffuse"),
        "{}",
        s[0]
    );
    let sp = hit_from_above(&f, 0.0, 0.0);
    assert_eq!(f.scene.params_at(&sp).unwrap(), [0.2, 0.4, 0.6]);
    // Two-sided: lit from behind too.
    let back = f.scene.intersect(&Ray::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z)).unwrap();
    assert!(f.scene.bsdf_at(&back).is_some());
    // The same file through SceneFile::load_with.
    assert_eq!(SceneFile::load_with(&p, true).unwrap().substitutions, f.substitutions);
}

/// A header that claims more pixels than [`rrf_scene::MAX_IMAGE_PIXELS`] is
/// refused before the pixels are allocated: a PNG of 64 × 4 294 967 064
/// pixels (what the image fuzz target found, in 182 bytes, asking for 824 GB;
/// its input is in `fuzz/crashes/image/`, where the fuzz build skips PNG's
/// checksums), and a PFM whose size line claims more than its data.
#[test]
fn images_that_claim_billions_of_pixels_are_refused() {
    use rrf_scene::{Image, Texture, TextureFilter, WrapMode};
    let dir = temp_dir("textures", "huge");
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let chunk = |png: &mut Vec<u8>, kind: &[u8], data: &[u8]| {
        png.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(data);
        png.extend(&body);
        png.extend(crc32fast::hash(&body).to_be_bytes());
    };
    let mut ihdr = 64u32.to_be_bytes().to_vec();
    ihdr.extend(0xFFFF_FF18u32.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    chunk(&mut png, b"IHDR", &ihdr);
    // An empty zlib stream: the header is read up to the first IDAT.
    chunk(&mut png, b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    chunk(&mut png, b"IEND", &[]);
    let path = dir.join("tall.png");
    fs::write(&path, &png).unwrap();
    let e = Texture::load(&path, false, WrapMode::Repeat, TextureFilter::Bilinear).unwrap_err().to_string();
    assert!(e.contains("tall.png") && e.contains("pixels: more than the 33554432"), "{e}");
    let pfm = dir.join("tall.pfm");
    fs::write(&pfm, b"PF\n100000 100000\n-1.0\n\0\0\0\0").unwrap();
    let e = Image::read_pfm(&pfm).unwrap_err().to_string();
    assert!(e.contains("tall.pfm"), "{e}");
}
