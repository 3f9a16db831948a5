// The GGX (Trowbridge–Reitz) microfacet lobe of glTF's metallic-roughness model: its normal
// distribution, Smith's height-correlated masking-shadowing, Schlick's Fresnel, and the
// sampling of its visible normals (Heitz 2018, "Sampling the GGX Distribution of Visible
// Normals") for glossy reflection rays. Mirrored in Rust (`ggx.rs`) for the reference.
// Prepended to shading.wgsl.

const PI: f32 = 3.14159265358979;
// The narrowest lobe: α below this is a mirror's delta, which a point light would never meet
// and whose D overflows; roughness 0 keeps a highlight 0.06° wide.
const MIN_ALPHA: f32 = 1e-3;

// Whether a surface of this roughness is glossy: its lobe is wider than MIN_ALPHA, so its
// reflection is traced by rays drawn from the lobe; a narrower one is a mirror (one ray).
fn is_glossy(roughness: f32) -> bool {
    return roughness * roughness > MIN_ALPHA;
}

// GGX's α from glTF's perceptual roughness.
fn ggx_alpha(roughness: f32) -> f32 {
    return max(roughness * roughness, MIN_ALPHA);
}

// Schlick's Fresnel from F0 at normal incidence to 1 at grazing angles.
fn schlick(f0: vec3<f32>, cos_theta: f32) -> vec3<f32> {
    let x = 1.0 - clamp(cos_theta, 0.0, 1.0);
    return f0 + (vec3<f32>(1.0) - f0) * (x * x * x * x * x);
}

// The distribution of normals D(h) at cos θ_h = `n_dot_h`, for α² = `a2`.
fn ggx_d(n_dot_h: f32, a2: f32) -> f32 {
    let k = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * k * k);
}

// Smith's Λ for a direction at cos θ = `c` (> 0) from the normal.
fn smith_lambda(c: f32, a2: f32) -> f32 {
    let c2 = c * c;
    return 0.5 * (sqrt(1.0 + a2 * (1.0 - c2) / c2) - 1.0);
}

// The specular BRDF times π (the renderer's lights carry no 1/π: `shade_surface`), for unit
// normal `n`, light `l`, eye `v`, all on the normal's side.
fn ggx_specular(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, f0: vec3<f32>, roughness: f32) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    let n_dot_v = dot(n, v);
    let h_sum = l + v;
    if n_dot_l <= 0.0 || n_dot_v <= 0.0 || dot(h_sum, h_sum) < 1e-12 {
        return vec3<f32>(0.0);
    }
    let h = normalize(h_sum);
    let alpha = ggx_alpha(roughness);
    let a2 = alpha * alpha;
    let g2 = 1.0 / (1.0 + smith_lambda(n_dot_v, a2) + smith_lambda(n_dot_l, a2));
    let d = ggx_d(max(dot(n, h), 0.0), a2);
    return schlick(f0, dot(v, h)) * (PI * d * g2 / (4.0 * n_dot_l * n_dot_v));
}

// A unit vector perpendicular to unit `n` (Duff et al. 2017's branchless basis).
fn tangent_of(n: vec3<f32>) -> vec3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    return vec3<f32>(1.0 + s * n.x * n.x * a, s * n.x * n.y * a, -s * n.x);
}

struct LobeSample {
    // The reflected direction (world).
    direction: vec3<f32>,
    // F(v·h)·G2/G1(v): the estimator's weight for a direction drawn from the visible normals;
    // 0 where the reflection goes below the surface.
    weight: vec3<f32>,
}

// A reflection of the eye direction `v` (towards the eye) about a visible normal of the lobe
// around `n`, drawn with the two uniform numbers `u` (Heitz 2018, listing 1).
fn sample_lobe(n: vec3<f32>, v: vec3<f32>, f0: vec3<f32>, roughness: f32, u: vec2<f32>) -> LobeSample {
    let alpha = ggx_alpha(roughness);
    let t = tangent_of(n);
    let b = cross(n, t);
    let v_local = vec3<f32>(dot(v, t), dot(v, b), max(dot(v, n), 1e-6));
    // The view direction in the hemisphere configuration (α = 1).
    let vh = normalize(vec3<f32>(alpha * v_local.x, alpha * v_local.y, v_local.z));
    let len2 = vh.x * vh.x + vh.y * vh.y;
    var t1 = vec3<f32>(1.0, 0.0, 0.0);
    if len2 > 0.0 {
        t1 = vec3<f32>(-vh.y, vh.x, 0.0) * inverseSqrt(len2);
    }
    let t2 = cross(vh, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * r * sin(phi);
    let nh = p1 * t1 + p2 * t2 + sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0)) * vh;
    let m_local = normalize(vec3<f32>(alpha * nh.x, alpha * nh.y, max(nh.z, 0.0)));
    let m = m_local.x * t + m_local.y * b + m_local.z * n;
    var out: LobeSample;
    out.direction = reflect(-v, m);
    let n_dot_l = dot(n, out.direction);
    out.weight = vec3<f32>(0.0);
    if n_dot_l > 0.0 {
        let a2 = alpha * alpha;
        let lambda_v = smith_lambda(v_local.z, a2);
        let g2_over_g1 = (1.0 + lambda_v) / (1.0 + lambda_v + smith_lambda(n_dot_l, a2));
        out.weight = schlick(f0, dot(v, m)) * g2_over_g1;
    }
    return out;
}

// The lobe's directional albedo ∫ f·cos over the hemisphere (what a white sky reflects), by
// Karis' fit of the split-sum table ("Physically Based Shading on Mobile", 2014): the
// denoiser divides a glossy pixel's samples by it and the shade pass multiplies it back, so
// its error cancels; the fit only has to be smooth and near.
fn lobe_albedo(f0: vec3<f32>, roughness: f32, n_dot_v: f32) -> vec3<f32> {
    let c0 = vec4<f32>(-1.0, -0.0275, -0.572, 0.022);
    let c1 = vec4<f32>(1.0, 0.0425, 1.04, -0.04);
    let r = roughness * c0 + c1;
    let a004 = min(r.x * r.x, exp2(-9.28 * clamp(n_dot_v, 1e-4, 1.0))) * r.x + r.y;
    let ab = vec2<f32>(-1.04, 1.04) * a004 + r.zw;
    return max(f0 * ab.x + ab.y, vec3<f32>(1e-3));
}
