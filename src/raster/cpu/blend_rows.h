#pragma once
// The float blends, vectorized across the 16 pixels of a tile row (GCC vector extensions: one
// AVX-512 register, two AVX2 or four SSE registers). Same stages and rules as the scalar
// templates in blend_forward.cpp / blend_backward.cpp, which serve the double-precision tests;
// the inner loop differs: a Gaussian's box rows are blended one whole tile row at a time,
// lanes outside the 3-sigma ellipse masked off (the box is only the ellipse's bounding box, so
// the ellipse test alone decides, exactly as in the scalar loop).
//
// This header is compiled once per instruction set (blend_rows_*.cpp) inside the namespace
// HS_SIMD_NAMESPACE; raster/cpu/blend_dispatch.cpp picks one at run time.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <new>
#include <vector>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu::HS_SIMD_NAMESPACE {

static_assert(HS_TILE_SIZE == 16, "a tile row is one 16-lane vector");

typedef float vf __attribute__((vector_size(64)));
typedef int32_t vi __attribute__((vector_size(64)));

/// Buffers of vf, 64-byte aligned: the blends read them with aligned vector moves, and
/// std::allocator<vf> does not give that alignment in every instruction set's translation unit
/// (the AVX2 one got 16-byte aligned blocks).
template <class T>
struct Aligned64 {
  using value_type = T;
  Aligned64() = default;
  template <class U>
  Aligned64(const Aligned64<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64))); }
  void deallocate(T* p, size_t) { ::operator delete(p, std::align_val_t(64)); }
  template <class U>
  bool operator==(const Aligned64<U>&) const { return true; }
  template <class U>
  bool operator!=(const Aligned64<U>&) const { return false; }
};
using vf_buffer = std::vector<vf, Aligned64<vf>>;

inline vf splat(float x) { return vf{} + x; }
inline vi splat_i(int32_t x) { return vi{} + x; }

// Comparisons and selects, one machine register at a time. Arithmetic on a 16-lane vector
// wider than the registers is split into registers by GCC, but a comparison or a ?: is
// lowered lane by lane with a branch per lane (GCC 12: the AVX2 and SSE2 builds of these blends
// ran 5x slower than AVX-512 for it); applied to each register's part, each is one instruction.
#if defined(__AVX512F__)
constexpr int kRegisterLanes = 16;
#elif defined(__AVX__)
constexpr int kRegisterLanes = 8;
#else
constexpr int kRegisterLanes = 4;
#endif
constexpr int kParts = 16 / kRegisterLanes;
typedef float rf __attribute__((vector_size(4 * kRegisterLanes)));
typedef int32_t ri __attribute__((vector_size(4 * kRegisterLanes)));
template <class R>
struct Parts {
  R part[kParts];
};
template <class R, class V>
__attribute__((always_inline)) inline Parts<R> parts_of(const V& v) {
  Parts<R> p;
  std::memcpy(&p, &v, sizeof v);
  return p;
}
template <class V, class R>
__attribute__((always_inline)) inline V whole_of(const Parts<R>& p) {
  V v;
  std::memcpy(&v, &p, sizeof v);
  return v;
}
/// op(a, b) per register: a mask (-1 where true) of two float vectors.
template <class Op>
__attribute__((always_inline)) inline vi compare(vf a, vf b, Op op) {
  const Parts<rf> x = parts_of<rf>(a), y = parts_of<rf>(b);
  Parts<ri> out;
  for (int i = 0; i < kParts; ++i) out.part[i] = op(x.part[i], y.part[i]);
  return whole_of<vi>(out);
}
__attribute__((always_inline)) inline vi lt(vf a, vf b) { return compare(a, b, [](rf x, rf y) { return x < y; }); }
__attribute__((always_inline)) inline vi le(vf a, vf b) { return compare(a, b, [](rf x, rf y) { return x <= y; }); }
__attribute__((always_inline)) inline vi gt(vf a, vf b) { return lt(b, a); }
__attribute__((always_inline)) inline vi ge(vf a, vf b) { return le(b, a); }
/// a < b on integer vectors.
__attribute__((always_inline)) inline vi lt_i(vi a, vi b) {
  const Parts<ri> x = parts_of<ri>(a), y = parts_of<ri>(b);
  Parts<ri> out;
  for (int i = 0; i < kParts; ++i) out.part[i] = x.part[i] < y.part[i];
  return whole_of<vi>(out);
}
/// mask ? a : b, lane-wise (mask lanes are 0 or -1).
template <class V, class R>
__attribute__((always_inline)) inline V select_parts(vi mask, V a, V b) {
  const Parts<ri> m = parts_of<ri>(mask);
  const Parts<R> x = parts_of<R>(a), y = parts_of<R>(b);
  Parts<R> out;
  for (int i = 0; i < kParts; ++i) out.part[i] = m.part[i] ? x.part[i] : y.part[i];
  return whole_of<V>(out);
}
__attribute__((always_inline)) inline vf select(vi mask, vf a, vf b) { return select_parts<vf, rf>(mask, a, b); }
__attribute__((always_inline)) inline vi select_i(vi mask, vi a, vi b) { return select_parts<vi, ri>(mask, a, b); }
// One register's min, max and lane bits: the only places the instruction sets differ.
/// x < y ? x : y and x > y ? x : y, lane-wise: exactly the x86 min / max instructions (y where
/// either is NaN), one instruction instead of a comparison and a blend. (AVX-512: the masked
/// form with every lane set; GCC 12 warns that the unmasked one reads an undefined register.)
__attribute__((always_inline)) inline rf register_min(rf x, rf y) {
#if defined(__AVX512F__)
  return rf(_mm512_mask_min_ps(__m512(x), 0xFFFF, __m512(x), __m512(y)));
#elif defined(__AVX__)
  return rf(_mm256_min_ps(__m256(x), __m256(y)));
#elif defined(__SSE2__)
  return rf(_mm_min_ps(__m128(x), __m128(y)));
#else
  return x < y ? x : y;
#endif
}
__attribute__((always_inline)) inline rf register_max(rf x, rf y) {
#if defined(__AVX512F__)
  return rf(_mm512_mask_max_ps(__m512(x), 0xFFFF, __m512(x), __m512(y)));
#elif defined(__AVX__)
  return rf(_mm256_max_ps(__m256(x), __m256(y)));
#elif defined(__SSE2__)
  return rf(_mm_max_ps(__m128(x), __m128(y)));
#else
  return x > y ? x : y;
#endif
}
/// Bit i set where lane i of a register's mask (lanes 0 or -1) is set.
__attribute__((always_inline)) inline uint32_t register_bits(ri m) {
#if defined(__AVX512DQ__)
  return uint32_t(_mm512_movepi32_mask(reinterpret_cast<__m512i>(m)));
#elif defined(__AVX512F__)
  return uint32_t(_mm512_test_epi32_mask(reinterpret_cast<__m512i>(m), reinterpret_cast<__m512i>(m)));
#elif defined(__AVX__)
  return uint32_t(_mm256_movemask_ps(reinterpret_cast<__m256>(m)));
#elif defined(__SSE2__)
  return uint32_t(_mm_movemask_ps(reinterpret_cast<__m128>(m)));
#else
  uint32_t bits = 0;
  for (int i = 0; i < kRegisterLanes; ++i) bits |= uint32_t(m[i] & 1) << i;
  return bits;
#endif
}

template <class Op>
__attribute__((always_inline)) inline vf per_register(vf a, vf b, Op op) {
  const Parts<rf> x = parts_of<rf>(a), y = parts_of<rf>(b);
  Parts<rf> out;
  for (int i = 0; i < kParts; ++i) out.part[i] = op(x.part[i], y.part[i]);
  return whole_of<vf>(out);
}
__attribute__((always_inline)) inline vf vmin(vf a, vf b) {
  return per_register(a, b, [](rf x, rf y) { return register_min(x, y); });
}
__attribute__((always_inline)) inline vf vmax(vf a, vf b) {
  return per_register(a, b, [](rf x, rf y) { return register_max(x, y); });
}
// any / all of a mask as one test of the OR (AND) of its registers: read through memory as
// eight 64-bit words, the AVX-512 build spent ~20 extract-and-or instructions on each, twice
// per row of the blends.
inline bool any(vi mask) {
  const Parts<ri> p = parts_of<ri>(mask);
  ri acc = p.part[0];
  for (int i = 1; i < kParts; ++i) acc |= p.part[i];
  return register_bits(acc) != 0;
}
inline bool all(vi mask) {
  const Parts<ri> p = parts_of<ri>(mask);
  ri acc = p.part[0];
  for (int i = 1; i < kParts; ++i) acc &= p.part[i];
  return register_bits(acc) == (uint32_t(1) << kRegisterLanes) - 1;
}
/// Bit i set where lane i of the mask is set.
inline uint32_t lane_bits(vi mask) {
  const Parts<ri> p = parts_of<ri>(mask);
  uint32_t bits = 0;
  for (int i = 0; i < kParts; ++i) bits |= register_bits(p.part[i]) << (i * kRegisterLanes);
  return bits;
}
/// Semantic channels are blended per (Gaussian, pixel) pair with the lanes running over the
/// channels, in blocks of 16 (D rounded up): far fewer operations than one row vector per
/// channel when a row has only a few contributing pixels.
inline int semantic_blocks(int D) { return (D + 15) / 16; }
/// Sum of the lanes as a tree of halves (a fixed order: deterministic).
inline float sum(vf v) {
  typedef float vf8 __attribute__((vector_size(32)));
  typedef float vf4 __attribute__((vector_size(16)));
  const vf8 a = __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7) +
                __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15);
  const vf4 b = __builtin_shufflevector(a, a, 0, 1, 2, 3) + __builtin_shufflevector(a, a, 4, 5, 6, 7);
  return (b[0] + b[2]) + (b[1] + b[3]);
}
/// dst = v, stored one register at a time. Where registers are narrower than 16 floats, GCC
/// lowers the store of a whole 16-lane vector to memory (the blends' per-row state arrays)
/// through a stack copy moved in 16-byte pieces via scalar registers; per register it is one
/// vector store each.
typedef float rf_alias __attribute__((vector_size(4 * kRegisterLanes), may_alias));
typedef int32_t ri_alias __attribute__((vector_size(4 * kRegisterLanes), may_alias));
template <class R, class V>
__attribute__((always_inline)) inline void store_parts(V& dst, const V& v) {
  if constexpr (kParts == 1) {
    dst = v;
  } else {
    const Parts<R> p = parts_of<R>(v);
    R* out = reinterpret_cast<R*>(&dst);
    for (int i = 0; i < kParts; ++i) out[i] = p.part[i];
  }
}
__attribute__((always_inline)) inline void store(vf& dst, const vf& v) { store_parts<rf_alias>(dst, v); }
__attribute__((always_inline)) inline void store(vi& dst, const vi& v) { store_parts<ri_alias>(dst, v); }

/// A row vector folded to one machine register (the sum of its parts). The backward blend
/// keeps its ten per-key accumulators register-wide: as 16-lane vectors they took 20 of AVX2's
/// 16 registers and spilled on every row. With AVX-512 the fold is the vector itself.
__attribute__((always_inline)) inline rf fold(vf v) {
  const Parts<rf> p = parts_of<rf>(v);
  rf a = p.part[0];
  for (int i = 1; i < kParts; ++i) a += p.part[i];
  return a;
}
/// Sum of a register's lanes in a fixed order (deterministic); sum() for AVX-512.
inline float sum_register(rf a) {
  if constexpr (kParts == 1) {
    return sum(whole_of<vf>(Parts<rf>{{a}}));
  } else {
    float lanes[kRegisterLanes];
    std::memcpy(lanes, &a, sizeof a);
    for (int width = kRegisterLanes / 2; width >= 1; width /= 2)
      for (int i = 0; i < width; ++i) lanes[i] += lanes[i + width];
    return lanes[0];
  }
}
/// Copies D values into SB blocks of 16 lanes, zero-padded.
inline void load_blocks(const float* h, int D, int SB, vf* blocks) {
  float* dst = reinterpret_cast<float*>(blocks);
  std::memcpy(dst, h, sizeof(float) * D);
  std::memset(dst + D, 0, sizeof(float) * (16 * SB - D));
}

/// exp(-p) for p in [0, 4.5] (the only range the blend needs), as 2^(-p log2 e): the integer
/// part goes into the exponent bits, the rest f in [-1/2, 1/2] through the degree-6 Taylor
/// polynomial of 2^f (|relative error| < 4e-7, well inside the tests' 1e-5).
__attribute__((always_inline)) inline vf exp_neg(vf p) {
  const vf t = p * -1.44269504f;                       // t in [-6.5, 0]
  const vi n = __builtin_convertvector(t - 0.5f, vi);  // truncation: round to nearest for t <= 0
  const vf f = t - __builtin_convertvector(n, vf);     // f in [-1/2, 1/2]
  vf q = splat(1.5403530e-4f);
  q = q * f + 1.3333558e-3f;
  q = q * f + 9.6181291e-3f;
  q = q * f + 5.5504109e-2f;
  q = q * f + 2.4022651e-1f;
  q = q * f + 6.9314718e-1f;
  q = q * f + 1.f;
  const vi bits = (n + 127) << 23;
  vf scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return q * scale;
}

/// One Gaussian over one tile row: the footprint rule of splat.h, lane-wise.
struct RowFootprint {
  vf dx, G, alpha;
  vi inside;   // within the ellipse and alpha >= 1/255
  vi clamped;  // alpha hit the 0.99 clamp
};

/// What the footprint of one Gaussian in one tile shares between its rows: the power
/// A dx^2 / 2 + B dx dy + C dy^2 / 2 is ax + (bx dy + C dy^2 / 2) with ax, bx per lane, so each
/// row costs one fused multiply-add and one add before the exponential. The forward and the
/// backward blend use this same function, so they make the same threshold decisions.
struct KeyTerms {
  vf dx, ax, bx;
  float v, half_C, opacity;
};

__attribute__((always_inline)) inline KeyTerms key_terms(const vf& px, float u, float v, float A, float B, float C,
                          float opacity) {
  KeyTerms k;
  k.dx = u - px;
  k.ax = (0.5f * A) * k.dx * k.dx;
  k.bx = B * k.dx;
  k.v = v;
  k.half_C = 0.5f * C;
  k.opacity = opacity;
  return k;
}

__attribute__((always_inline)) inline RowFootprint footprint(const KeyTerms& k, float py) {
  RowFootprint f;
  f.dx = k.dx;
  const float dy = k.v - py;
  const vf power = k.ax + (k.bx * dy + k.half_C * (dy * dy));
  const vi in_ellipse = le(power, splat(float(HS_MAX_POWER))) & ge(power, splat(0.f));
  f.G = exp_neg(vmin(splat(float(HS_MAX_POWER)), vmax(splat(0.f), power)));
  const vf a = k.opacity * f.G;
  f.inside = in_ellipse & ge(a, splat(float(HS_ALPHA_MIN)));
  f.clamped = gt(a, splat(float(HS_ALPHA_MAX)));
  f.alpha = select(f.clamped, splat(float(HS_ALPHA_MAX)), a);
  return f;
}

/// Prefetches every cache line of n floats.
inline void prefetch_lines(const float* p, int n) {
  const char* a = reinterpret_cast<const char*>(p);
  const char* e = reinterpret_cast<const char*>(p + n);
  for (; a < e; a += 64) __builtin_prefetch(a);
  if (n > 0) __builtin_prefetch(e - 1);
}

/// The blends visit Gaussians in depth order, i.e. at random places of the per-Gaussian
/// arrays: without help each key waits on several cache misses. Fetch the key `ahead` places
/// on (its Gaussian index was prefetched `ahead` keys before that). always_inline: as a plain
/// inline function GCC 12 took it for one without effects (a prefetch is not one) and dropped
/// the call, so the forward blend ran without any prefetch.
__attribute__((always_inline)) inline void prefetch_key(const GaussianView<float>& g, const Projected<float>& proj,
                         const TileBins& bins, uint64_t k, uint64_t end) {
  constexpr uint64_t ahead = 8;
  if (k + 2 * ahead < end) __builtin_prefetch(&bins.slot_owner[bins.slots[k + 2 * ahead]]);
  if (k + ahead >= end) return;
  const uint32_t gi = bins.slot_owner[bins.slots[k + ahead]];
  __builtin_prefetch(&proj.pixel_box[4 * gi]);
  __builtin_prefetch(&proj.mean2d[2 * gi]);
  __builtin_prefetch(&proj.conic[3 * gi]);
  __builtin_prefetch(&proj.opacity[gi]);
  __builtin_prefetch(&proj.p_cam[3 * gi + 2]);
  __builtin_prefetch(&g.colors[3 * gi]);
  if (g.semantic_dims) prefetch_lines(&g.semantics[size_t(g.semantic_dims) * gi], g.semantic_dims);
}

/// One Gaussian as the blends read it for a key: its 2D mean, conic, opacity, depth and colour.
struct KeyGaussian {
  float u, v, A, B, C, o, z;
  const float* c;
};

__attribute__((always_inline)) inline KeyGaussian key_gaussian(const GaussianView<float>& g,
                                                               const Projected<float>& proj, uint32_t gi) {
  KeyGaussian k;
  k.u = proj.mean2d[2 * gi];
  k.v = proj.mean2d[2 * gi + 1];
  k.A = proj.conic[3 * gi];
  k.B = proj.conic[3 * gi + 1];
  k.C = proj.conic[3 * gi + 2];
  k.o = proj.opacity[gi];
  k.z = proj.p_cam[3 * gi + 2];
  k.c = g.colors + 3 * gi;
  return k;
}

inline vf lane_x(int tx0) {
  vf x;
  for (int i = 0; i < 16; ++i) x[i] = float(tx0 + i);
  return x;
}

inline vi lane_index() {
  vi x;
  for (int i = 0; i < 16; ++i) x[i] = i;
  return x;
}

/// D values (from `src`, of which `avail` floats may be read) into SB blocks, lanes past D
/// zero. With the block count known at compile time (kSB > 0) and room to read whole blocks,
/// the copy is kSB fixed-size vector loads and one masked select instead of a library call.
template <int kSB>
inline void load_padded(const float* src, size_t avail, int D, int SB, vf* blocks) {
  if (kSB > 0 && avail >= size_t(16 * kSB)) {
    for (int b = 0; b < kSB; ++b) std::memcpy(&blocks[b], src + 16 * b, sizeof(vf));
    blocks[kSB - 1] = select(lt_i(lane_index(), splat_i(D - 16 * (kSB - 1))), blocks[kSB - 1], splat(0.f));
  } else {
    load_blocks(src, D, SB, blocks);
  }
}

/// The forward blend with the semantic block count fixed at compile time (kSB = 0: no
/// semantics; kSB > 0: the embedding and its accumulation stay in registers) or not (-1).
// One function of ~115 lines on purpose: it is the innermost loop of every render, and its
// row state (transmittance, accumulators, the staged key) must stay in vector registers across
// the key loop; the per-key set-up is already a helper (key_gaussian).
template <int kSB>
inline void blend_forward_impl(const GaussianView<float>& g, const Projected<float>& proj,
                               const TileBins& bins, const CameraParams<float>& cam, int D,
                               ForwardImages<float>& out, int threads) {
  const int W = cam.width, H = cam.height, tiles_x = cam.tiles_x();
  const int tiles = tiles_x * cam.tiles_y();
  const int SB = kSB >= 0 ? kSB : semantic_blocks(D);
  const size_t sem_values = size_t(g.semantic_dims) * g.count;
  size_t pairs = 0;

#pragma omp parallel num_threads(threads) reduction(+ : pairs)
  {
    vf T[16], rgb[3][16], depth[16], sil[16];
    vi last[16], done[16], blended[16];
    vf_buffer sem(size_t(HS_TILE_PIXELS) * SB);  // [pixel][channel block]
    vf_buffer h_dyn(kSB >= 0 ? 0 : SB);            // the Gaussian's embedding, padded
    vf h_fixed[kSB > 0 ? kSB : 1];
    vf* h_blocks = kSB >= 0 ? h_fixed : h_dyn.data();

#pragma omp for schedule(dynamic, 8)
    for (int tile = 0; tile < tiles; ++tile) {
      const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
      const int rows = std::min(HS_TILE_SIZE, H - ty0);
      const vf px = lane_x(tx0);
      const vi outside_image = ge(px, splat(float(W)));  // lanes past the right edge never blend
      for (int r = 0; r < 16; ++r) {
        T[r] = splat(1.f);
        rgb[0][r] = rgb[1][r] = rgb[2][r] = depth[r] = sil[r] = splat(0.f);
        last[r] = blended[r] = splat_i(0);
        done[r] = outside_image;
      }
      if constexpr (kSB != 0) std::fill(sem.begin(), sem.end(), splat(0.f));
      uint32_t live_rows = (1u << rows) - 1;  // rows not yet all done (rows <= 16)

      const uint64_t begin = bins.tile_ranges[2 * tile], end = bins.tile_ranges[2 * tile + 1];
      for (uint64_t k = begin; k < end && live_rows; ++k) {
        prefetch_key(g, proj, bins, k, end);
        const uint32_t gi = bins.slot_owner[bins.slots[k]];
        const int32_t* box = &proj.pixel_box[4 * gi];
        // Rows outside the box or already done need no footprint.
        const int y0 = std::max(box[1], ty0 + __builtin_ctz(live_rows));
        const int y1 = std::min(box[3], ty0 + 31 - __builtin_clz(live_rows));
        if (y0 > y1) continue;
        const KeyGaussian kg = key_gaussian(g, proj, gi);
        const float z = kg.z;
        const float* c = kg.c;
        if constexpr (kSB != 0) {
          const size_t at = size_t(g.semantic_dims) * gi;
          load_padded<kSB>(g.semantics + at, sem_values - at, D, SB, h_blocks);
        }
        const vi position = splat_i(int32_t(k - begin) + 1);
        const KeyTerms kt = key_terms(px, kg.u, kg.v, kg.A, kg.B, kg.C, kg.o);

        // All footprints first: the rows are independent, so their exp chains overlap.
        RowFootprint f_rows[HS_TILE_SIZE];
        for (int py = y0; py <= y1; ++py) f_rows[py - y0] = footprint(kt, float(py));
        for (int py = y0; py <= y1; ++py) {
          const int r = py - ty0;
          const RowFootprint& f = f_rows[py - y0];
          const vi ok = f.inside & ~done[r];
          if (!any(ok)) continue;
          const vf next_T = T[r] * (1.f - f.alpha);
          const vi saturates = ok & lt(next_T, splat(float(HS_T_MIN)));
          const vi contributes = ok & ~saturates;
          const vf w = select(contributes, f.alpha * T[r], splat(0.f));
          store(rgb[0][r], rgb[0][r] + c[0] * w);
          store(rgb[1][r], rgb[1][r] + c[1] * w);
          store(rgb[2][r], rgb[2][r] + c[2] * w);
          store(depth[r], depth[r] + z * w);
          store(sil[r], sil[r] + w);
          if constexpr (kSB != 0) {
            for (uint32_t bits = lane_bits(contributes); bits; bits &= bits - 1) {
              const int i = __builtin_ctz(bits);
              const float wi = w[i];
              vf* acc = &sem[size_t(r * 16 + i) * SB];
              for (int b = 0; b < SB; ++b) acc[b] += h_blocks[b] * wi;
            }
          }
          store(T[r], select(contributes, next_T, T[r]));
          store(last[r], select_i(contributes, position, last[r]));
          store(blended[r], blended[r] - contributes);  // masks are -1
          if (any(saturates)) {
            store(done[r], done[r] | saturates);
            if (all(done[r])) live_rows &= ~(1u << r);
          }
        }
      }

      const int lanes = std::min(HS_TILE_SIZE, W - tx0);
      for (int r = 0; r < rows; ++r) {
        const int py = ty0 + r;
        for (int i = 0; i < lanes; ++i) {
          const int x = tx0 + i;
          for (int ch = 0; ch < 3; ++ch) out.color.at(x, py, ch) = rgb[ch][r][i];
          out.depth.at(x, py) = depth[r][i];
          out.silhouette.at(x, py) = sil[r][i];
          out.final_T.at(x, py) = T[r][i];
          out.last_index.at(x, py) = last[r][i];
          pairs += size_t(blended[r][i]);
        }
        if constexpr (kSB != 0) {
          // Pixel by pixel, left to right: a whole-block store may run into the next pixels
          // of this tile row (written after it), never past the row's last pixel.
          float* dst = &out.semantics.at(tx0, py, 0);
          for (int i = 0; i < lanes; ++i) {
            const vf* src = &sem[size_t(r * 16 + i) * SB];
            if (kSB > 0 && i * D + 16 * kSB <= lanes * D)
              std::memcpy(dst + size_t(i) * D, src, sizeof(vf) * (kSB > 0 ? kSB : 1));
            else
              std::memcpy(dst + size_t(i) * D, src, sizeof(float) * D);
          }
        }
      }
    }
  }
  out.pairs = pairs;
}

inline void blend_forward_rows(const GaussianView<float>& g, const Projected<float>& proj,
                               const TileBins& bins, const CameraParams<float>& cam,
                               bool render_semantics, ForwardImages<float>& out, int threads) {
  const int D = render_semantics ? g.semantic_dims : 0;
  switch (semantic_blocks(D)) {
    case 0: return blend_forward_impl<0>(g, proj, bins, cam, D, out, threads);
    case 1: return blend_forward_impl<1>(g, proj, bins, cam, D, out, threads);
    case 2: return blend_forward_impl<2>(g, proj, bins, cam, D, out, threads);
    case 3: return blend_forward_impl<3>(g, proj, bins, cam, D, out, threads);
    case 4: return blend_forward_impl<4>(g, proj, bins, cam, D, out, threads);
    default: return blend_forward_impl<-1>(g, proj, bins, cam, D, out, threads);
  }
}

/// The backward blend; kSB as in blend_forward_impl (here: blocks of the channels with a
/// gradient).
// One function of ~190 lines on purpose: a split of its key loop into helpers for the
// transmittance walk, the suffix sums and the adjoint was measured 5-20 % slower (the row
// vectors spilled to memory between the calls), and this loop is half of a mapping iteration.
// The adjoint's rules are written beside each step; vjp.h holds the per-Gaussian ones.
template <int kSB>
inline void blend_backward_impl(const GaussianView<float>& g, const Projected<float>& proj,
                                const TileBins& bins, const CameraParams<float>& cam, int DS,
                                const Image<float>& final_T, const Image<int32_t>& last_index,
                                const GradImages<float>& grad, bool has_color, bool has_depth,
                                bool has_sil, std::vector<float>& records, int threads) {
  const int W = cam.width, H = cam.height, tiles_x = cam.tiles_x();
  const int tiles = tiles_x * cam.tiles_y();
  const int RW = record_width(g.semantic_dims);
  const size_t sem_values = size_t(g.semantic_dims) * g.count;
  records.resize(bins.keys.size() * size_t(RW));

#pragma omp parallel num_threads(threads)
  {
    // Per pixel: T, and P = sum_k dL/dO_k s_k, the suffix sums already weighted by the output
    // gradient, so that dL/da_i = T_i q_i - P / (1 - a_i) with q_i = sum_k dL/dO_k f_ik.
    vf T[16], P[16], dl_rgb[3][16], dl_depth[16], dl_sil[16];
    vi last[16];
    const int SB = kSB >= 0 ? kSB : semantic_blocks(DS);
    vf_buffer dl_sem(size_t(HS_TILE_PIXELS) * SB);  // [pixel][channel block]
    vf_buffer dyn(kSB >= 0 ? 0 : 2 * SB);
    vf fixed[2 * (kSB > 0 ? kSB : 1)];
    vf* h_blocks = kSB >= 0 ? fixed : dyn.data();
    vf* acc_sem = h_blocks + SB;

#pragma omp for schedule(dynamic, 8)
    for (int tile = 0; tile < tiles; ++tile) {
      const uint64_t begin = bins.tile_ranges[2 * tile], end = bins.tile_ranges[2 * tile + 1];
      if (begin == end) continue;
      const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
      const int rows = std::min(HS_TILE_SIZE, H - ty0);
      const int lanes = std::min(HS_TILE_SIZE, W - tx0);
      const vf px = lane_x(tx0);
      vi row_last = splat_i(0);  // lane r: the largest last index of row r
      for (int r = 0; r < 16; ++r) {
        T[r] = P[r] = dl_rgb[0][r] = dl_rgb[1][r] = dl_rgb[2][r] = dl_depth[r] = dl_sil[r] =
            splat(0.f);
        last[r] = splat_i(0);  // lanes past the image edge keep last = 0: never contribute
        if (r >= rows) continue;
        const int py = ty0 + r;
        if constexpr (kSB != 0)
          for (int i = 0; i < 16; ++i)
            for (int b = 0; b < SB; ++b) dl_sem[size_t(r * 16 + i) * SB + b] = splat(0.f);
        int32_t row_max = 0;
        for (int i = 0; i < lanes; ++i) {
          const int x = tx0 + i;
          T[r][i] = final_T.at(x, py);
          last[r][i] = last_index.at(x, py);
          row_max = std::max(row_max, last[r][i]);
          if (has_color)
            for (int ch = 0; ch < 3; ++ch) dl_rgb[ch][r][i] = grad.color->at(x, py, ch);
          if (has_depth) dl_depth[r][i] = grad.depth->at(x, py);
          if (has_sil) dl_sil[r][i] = grad.silhouette->at(x, py);
          if constexpr (kSB != 0) {
            const float* src = &grad.semantics->at(x, py, 0);
            load_padded<kSB>(src, size_t(grad.semantics->data.data() + grad.semantics->data.size() - src),
                             DS, SB, &dl_sem[size_t(r * 16 + i) * SB]);
          }
        }
        row_last[r] = row_max;
      }
      int32_t tile_last = 0;
      for (int r = 0; r < 16; ++r) tile_last = std::max(tile_last, row_last[r]);

      // Keys past every pixel's last contributor touch nothing: their records are zero.
      const uint64_t live_end = begin + std::min<uint64_t>(end - begin, uint64_t(tile_last));
      for (uint64_t k = live_end; k < end; ++k) {
        float* rec = &records[size_t(bins.slots[k]) * RW];
        std::fill(rec, rec + RW, 0.f);
      }

      for (uint64_t k = live_end; k-- > begin;) {
        if (k >= begin + 16) {  // the same prefetch, walking backwards
          __builtin_prefetch(&bins.slot_owner[bins.slots[k - 16]]);
          const uint32_t ga = bins.slot_owner[bins.slots[k - 8]];
          __builtin_prefetch(&proj.pixel_box[4 * ga]);
          __builtin_prefetch(&proj.mean2d[2 * ga]);
          __builtin_prefetch(&proj.conic[3 * ga]);
          __builtin_prefetch(&proj.opacity[ga]);
          __builtin_prefetch(&proj.p_cam[3 * ga + 2]);
          __builtin_prefetch(&g.colors[3 * ga]);
          if constexpr (kSB != 0) prefetch_lines(&g.semantics[size_t(g.semantic_dims) * ga], DS);
        }
        const uint32_t slot = bins.slots[k];
        const uint32_t gi = bins.slot_owner[slot];
        float* rec = &records[size_t(slot) * RW];
        const vi position = splat_i(int32_t(k - begin));  // contributes where position < last
        // Rows whose pixels all stopped before this key need no footprint.
        const uint32_t live_rows = lane_bits(lt_i(position, row_last));
        const int32_t* box = &proj.pixel_box[4 * gi];
        const int y0 = live_rows ? std::max(box[1], ty0 + __builtin_ctz(live_rows)) : 1;
        const int y1 = live_rows ? std::min(box[3], ty0 + 31 - __builtin_clz(live_rows)) : 0;
        if (y0 > y1) {
          std::fill(rec, rec + RW, 0.f);
          continue;
        }
        const KeyGaussian kg = key_gaussian(g, proj, gi);
        const float v = kg.v, A = kg.A, B = kg.B, C = kg.C, z = kg.z;
        const float* c = kg.c;
        if constexpr (kSB != 0) {
          const size_t at = size_t(g.semantic_dims) * gi;
          load_padded<kSB>(g.semantics + at, sem_values - at, DS, SB, h_blocks);
          for (int b = 0; b < SB; ++b) acc_sem[b] = splat(0.f);
        }

        rf acc_mx = rf{}, acc_my = acc_mx, acc_A = acc_mx, acc_B = acc_mx, acc_C = acc_mx,
           acc_o = acc_mx, acc_r = acc_mx, acc_g = acc_mx, acc_b = acc_mx, acc_z = acc_mx;
        bool touched = false;

        const KeyTerms kt = key_terms(px, kg.u, v, A, B, C, kg.o);
        RowFootprint f_rows[HS_TILE_SIZE];
        for (int py = y0; py <= y1; ++py) f_rows[py - y0] = footprint(kt, float(py));
        for (int py = y0; py <= y1; ++py) {
          const int r = py - ty0;
          const RowFootprint& f = f_rows[py - y0];
          const vi ok = f.inside & lt_i(position, last[r]);
          if (!any(ok)) continue;
          touched = true;
          // One division for both quotients by 1 - a (a vector division is the slowest
          // instruction of the loop; a <= 0.99 keeps the reciprocal well conditioned).
          const vf inv_one_minus_alpha = 1.f / (1.f - f.alpha);
          const vf T_i = select(ok, T[r] * inv_one_minus_alpha, T[r]);
          const vf w = select(ok, f.alpha * T_i, splat(0.f));
          const uint32_t ok_bits = kSB != 0 ? lane_bits(ok) : 0;

          // q = sum_k dL/dO_k f_k; the semantic part is a dot product per pixel.
          vf q = dl_rgb[0][r] * c[0] + dl_rgb[1][r] * c[1] + dl_rgb[2][r] * c[2] +
                 dl_depth[r] * z + dl_sil[r];
          if constexpr (kSB != 0) {
            alignas(64) float q_sem[16] = {};
            for (uint32_t bits = ok_bits; bits; bits &= bits - 1) {
              const int i = __builtin_ctz(bits);
              const vf* dl = &dl_sem[size_t(r * 16 + i) * SB];
              vf dot = dl[0] * h_blocks[0];
              for (int b = 1; b < SB; ++b) dot += dl[b] * h_blocks[b];
              q_sem[i] = sum(dot);
            }
            vf qs;
            std::memcpy(&qs, q_sem, sizeof qs);
            q += qs;
          }
          const vf dL_dalpha = select(ok, T_i * q - P[r] * inv_one_minus_alpha, splat(0.f));
          store(P[r], P[r] + w * q);
          store(T[r], T_i);

          acc_r += fold(w * dl_rgb[0][r]);
          acc_g += fold(w * dl_rgb[1][r]);
          acc_b += fold(w * dl_rgb[2][r]);
          acc_z += fold(w * dl_depth[r]);
          if constexpr (kSB != 0) {
            for (uint32_t bits = ok_bits; bits; bits &= bits - 1) {  // dL/dh += w dL/dH
              const int i = __builtin_ctz(bits);
              const float wi = w[i];
              const vf* dl = &dl_sem[size_t(r * 16 + i) * SB];
              for (int b = 0; b < SB; ++b) acc_sem[b] += dl[b] * wi;
            }
          }

          // alpha = o G, G = exp(-power); a clamped alpha passes no gradient.
          const vf g_alpha = select(f.clamped, splat(0.f), dL_dalpha);
          acc_o += fold(g_alpha * f.G);
          const vf dL_dpower = -g_alpha * f.alpha;
          const float dy = v - float(py);
          acc_mx += fold(dL_dpower * (A * f.dx + B * dy));
          acc_my += fold(dL_dpower * (C * dy + B * f.dx));
          acc_A += fold(dL_dpower * 0.5f * f.dx * f.dx);
          acc_B += fold(dL_dpower * f.dx * dy);
          acc_C += fold(dL_dpower * (0.5f * dy * dy));
        }

        // Each slot is written exactly once.
        if (!touched) {
          std::fill(rec, rec + RW, 0.f);
          continue;
        }
        rec[kRecordMean2d + 0] = sum_register(acc_mx);
        rec[kRecordMean2d + 1] = sum_register(acc_my);
        rec[kRecordConic + 0] = sum_register(acc_A);
        rec[kRecordConic + 1] = sum_register(acc_B);
        rec[kRecordConic + 2] = sum_register(acc_C);
        rec[kRecordOpacity] = sum_register(acc_o);
        rec[kRecordColor + 0] = sum_register(acc_r);
        rec[kRecordColor + 1] = sum_register(acc_g);
        rec[kRecordColor + 2] = sum_register(acc_b);
        rec[kRecordDepth] = sum_register(acc_z);
        float* rs = rec + kRecordSemantics;
        if constexpr (kSB != 0) {
          for (int b = 0; b + 1 < SB; ++b) std::memcpy(rs + 16 * b, &acc_sem[b], sizeof(vf));
          for (int d = 16 * (SB - 1); d < DS; ++d) rs[d] = acc_sem[SB - 1][d - 16 * (SB - 1)];
        }
        std::fill(rs + DS, rec + RW, 0.f);  // channels without a gradient
      }
    }
  }
}

inline void blend_backward_rows(const GaussianView<float>& g, const Projected<float>& proj,
                                const TileBins& bins, const CameraParams<float>& cam,
                                bool semantics_rendered, const Image<float>& final_T,
                                const Image<int32_t>& last_index, const GradImages<float>& grad,
                                std::vector<float>& records, int threads) {
  const int D = semantics_rendered ? g.semantic_dims : 0;
  const auto present = [](const Image<float>* im) { return im && !im->empty(); };
  const bool has_color = present(grad.color), has_depth = present(grad.depth),
             has_sil = present(grad.silhouette), has_sem = D && present(grad.semantics);
  const int DS = has_sem ? D : 0;  // semantic channels with a gradient
#define HS_BACKWARD(SBV)                                                                      \
  return blend_backward_impl<SBV>(g, proj, bins, cam, DS, final_T, last_index, grad, has_color, \
                                  has_depth, has_sil, records, threads)
  switch (semantic_blocks(DS)) {
    case 0: HS_BACKWARD(0);
    case 1: HS_BACKWARD(1);
    case 2: HS_BACKWARD(2);
    case 3: HS_BACKWARD(3);
    case 4: HS_BACKWARD(4);
    default: HS_BACKWARD(-1);
  }
#undef HS_BACKWARD
}

// The entry points blend_dispatch.cpp calls, one pair per compiled instruction set.
void forward(const GaussianView<float>& g, const Projected<float>& proj, const TileBins& bins,
             const CameraParams<float>& cam, bool render_semantics, ForwardImages<float>& out,
             int threads) {
  blend_forward_rows(g, proj, bins, cam, render_semantics, out, threads);
}

void backward(const GaussianView<float>& g, const Projected<float>& proj, const TileBins& bins,
              const CameraParams<float>& cam, bool semantics_rendered,
              const Image<float>& final_T, const Image<int32_t>& last_index,
              const GradImages<float>& grad, std::vector<float>& records, int threads) {
  blend_backward_rows(g, proj, bins, cam, semantics_rendered, final_T, last_index, grad,
                      records, threads);
}

}  // namespace hierslam::cpu::HS_SIMD_NAMESPACE
