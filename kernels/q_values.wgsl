// Q-values of a batch of states for every module, joint and action (SPEC §8): the CMAC coding
// of src/cmac/index.rs and the sums of src/cmac/table.rs, in the same f32 operations and the
// same order, over the same weight layout [module][joint][tiling][cell][16].
//
// One invocation per (state, module, joint); it writes the 16 floats of that (11 Q-values,
// then 5 zeros) at q[((state * modules + module) * 2 + joint) * 16 ..].

struct Params {
    lo: vec4<f32>,          // lower edge of cell 0 of tiling 0, per input (θ1, θ̇1, θ2, θ̇2)
    inv_width: vec4<f32>,   // 1 / (K Δ) per input
    n_states: u32,
    modules: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> states: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> weights: array<f32>;
@group(0) @binding(3) var<storage, read_write> q: array<f32>;

const TILINGS: u32 = 4u;
const CELLS: u32 = 5184u;
const STRIDE: u32 = 16u;
const ACTIONS: u32 = 11u;
const QP: u32 = 12u;
const QV: u32 = 6u;
const VELOCITY_LIMIT: f32 = 10.0;

// The cell along one input of tiling k, from the scaled coordinate u = (x − lo) / (K Δ):
// u clamped to [−1, cells + 1], then trunc((u + k/K) + 1) − 1, clamped to the cells.
fn cell_along(u_in: f32, tiling: u32, cells: u32) -> u32 {
    let u = min(max(u_in, -1.0), f32(cells) + 1.0);
    let c = i32((u + f32(tiling) / 4.0) + 1.0) - 1;
    return u32(clamp(c, 0, i32(cells) - 1));
}

@compute @workgroup_size(64)
fn q_values(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let per_state = params.modules * 2u;
    // Dispatches over 65,535 workgroups are folded into a second dimension.
    let id = gid.y * groups.x * 64u + gid.x;
    if (id >= params.n_states * per_state) {
        return;
    }
    let s = id / per_state;
    let module_joint = id % per_state;
    let x = states[s];
    var v = x;
    v.y = min(max(x.y, -VELOCITY_LIMIT), VELOCITY_LIMIT);
    v.w = min(max(x.w, -VELOCITY_LIMIT), VELOCITY_LIMIT);
    let u = (v - params.lo) * params.inv_width;
    var sums: array<f32, 16>;
    for (var k = 0u; k < TILINGS; k = k + 1u) {
        let cell = ((cell_along(u.x, k, QP) * QV + cell_along(u.y, k, QV)) * QP + cell_along(u.z, k, QP)) * QV
            + cell_along(u.w, k, QV);
        let base = ((module_joint * TILINGS + k) * CELLS + cell) * STRIDE;
        for (var a = 0u; a < ACTIONS; a = a + 1u) {
            sums[a] = sums[a] + weights[base + a];
        }
    }
    let o = id * STRIDE;
    for (var a = 0u; a < STRIDE; a = a + 1u) {
        q[o + a] = sums[a];
    }
}
