// ---------------------------------------------------------------------------
// The evaluation functions (the same text for every model; the constants,
// bindings, rrf_tanh and rrf_assemble above are generated).
// None uses workgroup memory, barriers or derivatives, so every function may
// be called from compute, fragment and vertex shaders alike.
// ---------------------------------------------------------------------------

// The buffer word `i` read as an f32.
fn rrf_f32(i: u32) -> f32 {
    return bitcast<f32>(rrf_model[i]);
}

// The root node of an object's tree, RRF_NO_OBJECT for an object without a
// model: a binary search of the object table (sorted by id).
fn rrf_root(object: u32) -> u32 {
    var lo = 0u;
    var hi = RRF_OBJECT_COUNT;
    while (lo < hi) {
        let mid = (lo + hi) / 2u;
        let id = rrf_model[RRF_OBJECTS + 2u * mid];
        if (id == object) {
            return rrf_model[RRF_OBJECTS + 2u * mid + 1u];
        }
        if (id < object) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return RRF_NO_OBJECT;
}

// The direction from `x_p` toward an object's view anchor `c` (rrf-core's
// `anchored_view`), zero where it is not defined: the squared length tested
// on its bits (zero, infinite or NaN give zero; see rrf_is_nan for why).
fn rrf_anchored(c: vec3<f32>, x_p: vec3<f32>) -> vec3<f32> {
    let d = c - x_p;
    let s = d.x * d.x + d.y * d.y + d.z * d.z;
    let bits = bitcast<u32>(s);
    if (bits == 0u || bits >= 0x7f800000u) {
        return vec3<f32>(0.0);
    }
    return d * (1.0 / sqrt(s));
}

// Whether `x` is NaN, tested on its bits: WGSL lets an implementation
// assume that floats are finite and fold `x != x` away.
fn rrf_is_nan(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u;
}

// The kd-tree walk: at a split on `dim` at `value`, `x[dim] < value` goes to
// the below child, anything else (NaN included) to the above child. Returns
// the word offset of the leaf record. The walk is bounded by the deepest
// leaf, so even a damaged buffer cannot loop forever.
fn rrf_find_leaf(root: u32, raw: ptr<function, array<f32, RRF_DIM>>) -> u32 {
    var node = root;
    for (var step = 0u; step <= RRF_MAX_DEPTH; step++) {
        let at = RRF_NODES + 4u * node;
        let dim = rrf_model[at];
        if (dim == RRF_LEAF_TAG) {
            return rrf_model[at + 1u];
        }
        let x = (*raw)[min(dim, RRF_DIM - 1u)];
        if (!rrf_is_nan(x) && x < rrf_f32(at + 1u)) {
            node = rrf_model[at + 2u];
        } else {
            node = rrf_model[at + 3u];
        }
    }
    return RRF_NO_LEAF;
}

// One kept raw input normalised, gain·(x − xoffset) + YMIN, and clamped to
// [YMIN, YMAX]; NaN reads as YMIN and ±inf as YMAX/YMIN, as on the CPU
// (tested on the bits, see rrf_is_nan).
fn rrf_normalise(x: f32, gain: f32, xoffset: f32) -> f32 {
    let bits = bitcast<u32>(x);
    let magnitude = bits & 0x7fffffffu;
    if (magnitude > 0x7f800000u) {
        return RRF_YMIN;
    }
    if (magnitude == 0x7f800000u) {
        return select(RRF_YMAX, RRF_YMIN, bits != magnitude);
    }
    return clamp(gain * (x - xoffset) + RRF_YMIN, RRF_YMIN, RRF_YMAX);
}

// The network of the leaf record at `leaf` on a raw input vector. Hidden
// layers are tanh, the output layer is linear; each sum starts at the bias
// and adds the products in input order over the row's input span, as
// rrf-core's `Dense` does (the weights outside it are zero: skipping them
// gives the same result).
// Activations live in one private array: the current layer's inputs at
// `src`, its outputs at `dst`, the two halves swapping after each layer.
fn rrf_eval_leaf(leaf: u32, raw: ptr<function, array<f32, RRF_DIM>>) -> vec3<f32> {
    var act: array<f32, RRF_ACTIVATIONS>;
    let n_in = rrf_model[leaf];
    let n_layers = rrf_model[leaf + 1u];
    let mask = leaf + 4u;
    let norm = mask + n_in;
    for (var k = 0u; k < n_in; k++) {
        let x = (*raw)[min(rrf_model[mask + k], RRF_DIM - 1u)];
        act[k] = rrf_normalise(x, rrf_f32(norm + 2u * k), rrf_f32(norm + 2u * k + 1u));
    }
    let out_norm = norm + 2u * n_in;
    var layer = out_norm + 6u;
    var src = 0u;
    var dst = RRF_MAX_WIDTH;
    for (var l = 0u; l < n_layers; l++) {
        let width_in = rrf_model[layer];
        let width_out = rrf_model[layer + 1u];
        let bias = layer + 2u;
        let spans = bias + width_out;
        let weights = spans + width_out;
        let hidden = l + 1u < n_layers;
        for (var j = 0u; j < width_out; j++) {
            var acc = rrf_f32(bias + j);
            let row = weights + j * width_in;
            let span = rrf_model[spans + j];
            let end = min(span >> 16u, width_in);
            for (var k = span & 0xffffu; k < end; k++) {
                acc = acc + rrf_f32(row + k) * act[src + k];
            }
            act[dst + j] = select(acc, rrf_tanh(acc), hidden);
        }
        layer = weights + width_out * width_in;
        let t = src;
        src = dst;
        dst = t;
    }
    // De-normalise the three outputs, (y − YMIN)/gain + xoffset, and decode
    // them: as they are (code 0) or z^(code + 1) with z = max(y, 0),
    // multiplied left to right (code 1 squares, code 2 cubes).
    let y = vec3<f32>(act[src], act[src + 1u], act[src + 2u]);
    let gain = vec3<f32>(rrf_f32(out_norm), rrf_f32(out_norm + 1u), rrf_f32(out_norm + 2u));
    let xoffset = vec3<f32>(rrf_f32(out_norm + 3u), rrf_f32(out_norm + 4u), rrf_f32(out_norm + 5u));
    let linear = (y - RRF_YMIN) / gain + xoffset;
    let code = rrf_model[leaf + 2u];
    if (code == 0u) {
        return linear;
    }
    let z = max(linear, vec3<f32>(0.0));
    var r = z;
    for (var k = 0u; k < code; k++) {
        r = r * z;
    }
    return r;
}

// Φ of the tree rooted at `root` for an assembled raw input vector.
fn rrf_eval_raw(root: u32, raw: ptr<function, array<f32, RRF_DIM>>) -> vec3<f32> {
    let leaf = rrf_find_leaf(root, raw);
    if (leaf == RRF_NO_LEAF) {
        return vec3<f32>(0.0);
    }
    return rrf_eval_leaf(leaf, raw);
}

// Indirect radiance at `x_p` toward the viewer for a unit-intensity point
// light at `l` (rrf-core's `SceneRrf::eval`): `v` points from the surface to
// the viewer, `n` is the shading normal on the viewer's side, `a` holds the
// RRF_N_P material parameters (entries past RRF_N_P are ignored). An object
// without a model gives 0.
fn rrf_eval(object: u32, x_p: vec3<f32>, v: vec3<f32>, l: vec3<f32>, n: vec3<f32>, a: array<f32, RRF_N_A>) -> vec3<f32> {
    let root = rrf_root(object);
    if (root == RRF_NO_OBJECT) {
        return vec3<f32>(0.0);
    }
    var raw = rrf_assemble(x_p, rrf_view(object, x_p, v), l, n, a);
    return rrf_eval_raw(root, &raw);
}
