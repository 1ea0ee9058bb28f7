// The counting sort that rebuilds the grid every step: clear the bucket counts, count the
// particles per bucket (removing the dead ones to an extra bucket T at the end), exclusive
// prefix sum over the T + 1 counts in three passes, scatter the particles in bucket order.

const SCAN_BLOCK: u32 = 1024u;

var<workgroup> shared_u: array<u32, WG>;

fn cells_total() -> u32 { return table_size() + 1u; }

@compute @workgroup_size(256)
fn clear_grid(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i < cells_total()) {
        atomicStore(&cell_count[i], 0u);
    }
    if (i < CONTROL_SLOTS) {
        atomicStore(&control[i], 0u);
    }
}

fn in_kill_volume(x: vec3<f32>) -> bool {
    for (var k = 0u; k < P.iters.w; k = k + 1u) {
        let lo = P.kill[2u * k].xyz;
        let hi = P.kill[2u * k + 1u].xyz;
        if (all(x >= lo) && all(x <= hi)) {
            return true;
        }
    }
    return false;
}

@compute @workgroup_size(256)
fn count_cells(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_start()) {
        return;
    }
    let x = pos[i].xyz;
    let v = vel[i].xyz;
    var bucket: u32;
    if (!(is_finite3(x) && is_finite3(v))) {
        bucket = table_size();
        atomicAdd(&control[C_NON_FINITE], 1u);
    } else if (!(all(x >= P.domain_min.xyz) && all(x <= P.domain_max.xyz)) || in_kill_volume(x)) {
        bucket = table_size();
        atomicAdd(&control[C_REMOVED], 1u);
    } else {
        bucket = bucket_of(cell_of(x));
    }
    let rank = atomicAdd(&cell_count[bucket], 1u);
    pkey[i] = vec2<u32>(bucket, rank);
}

// Inclusive scan of one value per invocation over the workgroup (Hillis–Steele).
fn scan_workgroup(lid: u32, v: u32) -> u32 {
    shared_u[lid] = v;
    workgroupBarrier();
    for (var off = 1u; off < WG; off = off << 1u) {
        var t = 0u;
        if (lid >= off) {
            t = shared_u[lid - off];
        }
        workgroupBarrier();
        shared_u[lid] = shared_u[lid] + t;
        workgroupBarrier();
    }
    return shared_u[lid];
}

// Pass 1: exclusive scan inside blocks of SCAN_BLOCK counts (4 per invocation); block totals
// go to scan_sums.
@compute @workgroup_size(256)
fn scan_blocks(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let base = wid.x * SCAN_BLOCK + lid * 4u;
    let total = cells_total();
    var c: array<u32, 4>;
    var sum = 0u;
    for (var k = 0u; k < 4u; k = k + 1u) {
        var v = 0u;
        if (base + k < total) {
            v = atomicLoad(&cell_count[base + k]);
        }
        c[k] = v;
        sum = sum + v;
    }
    let inclusive = scan_workgroup(lid, sum);
    var run = inclusive - sum;
    for (var k = 0u; k < 4u; k = k + 1u) {
        if (base + k < total) {
            cell_start[base + k] = run;
        }
        run = run + c[k];
    }
    if (lid == WG - 1u) {
        scan_sums[wid.x] = inclusive;
    }
}

// Pass 2: one workgroup scans the block totals in place (exclusive), in chunks of WG.
@compute @workgroup_size(256)
fn scan_block_sums(@builtin(local_invocation_id) lid3: vec3<u32>) {
    let lid = lid3.x;
    let blocks = (cells_total() + SCAN_BLOCK - 1u) / SCAN_BLOCK;
    var carry = 0u;
    for (var first = 0u; first < blocks; first = first + WG) {
        let k = first + lid;
        var v = 0u;
        if (k < blocks) {
            v = scan_sums[k];
        }
        let inclusive = scan_workgroup(lid, v);
        if (k < blocks) {
            scan_sums[k] = carry + inclusive - v;
        }
        carry = carry + workgroupUniformLoad(&shared_u[WG - 1u]);
    }
}

// Pass 3: adds each block's offset.
@compute @workgroup_size(256)
fn scan_add(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i < cells_total()) {
        cell_start[i] = cell_start[i] + scan_sums[i / SCAN_BLOCK];
    }
    if (i == 0u) {
        atomicStore(&control[C_LIVE], 0u);
    }
}

// Moves every particle to its sorted slot (dead ones after the live ones).
@compute @workgroup_size(256)
fn scatter(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_start()) {
        return;
    }
    let key = pkey[i];
    let dst = cell_start[key.x] + key.y;
    spos[dst] = pos[i];
    svel[dst] = vel[i];
    skappa[dst] = kappa[i];
    sids[dst] = ids[i];
}
