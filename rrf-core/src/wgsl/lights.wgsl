
// Indirect radiance under every light of `rrf_lights`,
// Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a) (rrf-core's `SceneRrf::eval_lights`; the
// network is trained for a unit-intensity light, and light transport is
// linear). The sum is in f32, where the CPU sums in f64.
fn rrf_eval_lights(object: u32, x_p: vec3<f32>, v: vec3<f32>, n: vec3<f32>, a: array<f32, RRF_N_A>) -> vec3<f32> {
    let root = rrf_root(object);
    if (root == RRF_NO_OBJECT) {
        return vec3<f32>(0.0);
    }
    var raw = rrf_assemble(x_p, rrf_view(object, x_p, v), vec3<f32>(0.0), n, a);
    var sum = vec3<f32>(0.0);
    let count = arrayLength(&rrf_lights);
    for (var k = 0u; k < count; k++) {
        let light = rrf_lights[k];
        raw[6] = light.position.x;
        raw[7] = light.position.y;
        raw[8] = light.position.z;
        sum = sum + light.intensity.xyz * rrf_eval_raw(root, &raw);
    }
    return sum;
}
