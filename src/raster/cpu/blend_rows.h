#pragma once
// The float blends, vectorized across the pixels of a tile row, one machine register at a time
// (GCC vector extensions: a 16-pixel row is one AVX-512 register, two AVX2 or four SSE
// registers). Same stages and rules as the scalar templates in blend_forward.cpp /
// blend_backward.cpp, which serve the double-precision tests; the inner loop differs: a tile is
// cut into column strips one register wide (the whole tile with AVX-512), and a Gaussian's box
// rows are blended one strip row at a time in the strips its box reaches, lanes outside the
// 3-sigma ellipse masked off (the box is only the ellipse's bounding box, so the ellipse test
// alone decides, exactly as in the scalar loop). Most boxes are a few pixels wide: on the
// 1200x680 benchmark scene 71 % of a Gaussian's tile rows lie in one 8-pixel half, which AVX2
// then blends with one register instead of two.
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

static_assert(HS_TILE_SIZE == 16, "a tile row is 16 lanes");

/// 16 lanes: the semantic channel blocks (below).
typedef float vf __attribute__((vector_size(64)));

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

// One machine register: the width the row loops work at. Arithmetic, comparisons and ?: on a
// register-wide vector are one instruction each; on a 16-lane vector wider than the registers
// GCC 12 lowers a comparison or a ?: lane by lane with a branch per lane, which is why the row
// state is kept as registers (a strip of kRegisterLanes columns of the tile) and not as rows.
#if defined(__AVX512F__)
constexpr int kRegisterLanes = 16;
#elif defined(__AVX__)
constexpr int kRegisterLanes = 8;
#else
constexpr int kRegisterLanes = 4;
#endif
/// Column strips per tile, each one register wide.
constexpr int kStrips = 16 / kRegisterLanes;
typedef float rf __attribute__((vector_size(4 * kRegisterLanes)));
typedef int32_t ri __attribute__((vector_size(4 * kRegisterLanes)));

inline rf rsplat(float x) { return rf{} + x; }
inline ri rsplat_i(int32_t x) { return ri{} + x; }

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
__attribute__((always_inline)) inline bool any(ri m) { return register_bits(m) != 0; }
__attribute__((always_inline)) inline bool all(ri m) {
  return register_bits(m) == (uint32_t(1) << kRegisterLanes) - 1;
}

/// A 16-lane vector as registers, and back.
struct Registers {
  rf part[kStrips];
};
__attribute__((always_inline)) inline Registers registers_of(const vf& v) {
  Registers r;
  std::memcpy(&r, &v, sizeof v);
  return r;
}
__attribute__((always_inline)) inline vf vector_of(const Registers& r) {
  vf v;
  std::memcpy(&v, &r, sizeof v);
  return v;
}

/// Semantic channels are blended per (Gaussian, pixel) pair with the lanes running over the
/// channels, in blocks of 16 (D rounded up): far fewer operations than one row vector per
/// channel when a row has only a few contributing pixels.
inline int semantic_blocks(int D) { return (D + 15) / 16; }
/// acc += x w over n blocks of 16 lanes, one register at a time. (Written as vf * float, GCC 12
/// builds the 16-lane broadcast of w lane by lane on the stack where 16 lanes are two or four
/// registers, and the wide reload then waits on four narrow stores: 2x slower semantic blends.)
__attribute__((always_inline)) inline void add_scaled_blocks(vf* acc, const vf* x, float w, int n) {
  typedef float ra __attribute__((vector_size(4 * kRegisterLanes), may_alias));
  ra* a = reinterpret_cast<ra*>(acc);
  const ra* b = reinterpret_cast<const ra*>(x);
  const ra wv = ra{} + w;
  for (int j = 0; j < n * kStrips; ++j) a[j] += b[j] * wv;
}
/// Sum of the lanes as a tree of halves (a fixed order: deterministic).
inline float sum(vf v) {
  typedef float vf8 __attribute__((vector_size(32)));
  typedef float vf4 __attribute__((vector_size(16)));
  const vf8 a = __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7) +
                __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15);
  const vf4 b = __builtin_shufflevector(a, a, 0, 1, 2, 3) + __builtin_shufflevector(a, a, 4, 5, 6, 7);
  return (b[0] + b[2]) + (b[1] + b[3]);
}
/// Sum of a register's lanes in a fixed order (deterministic); sum() for AVX-512.
inline float sum_register(rf a) {
  if constexpr (kStrips == 1) {
    return sum(vector_of(Registers{{a}}));
  } else {
    float lanes[kRegisterLanes];
    std::memcpy(lanes, &a, sizeof a);
    for (int width = kRegisterLanes / 2; width >= 1; width /= 2)
      for (int i = 0; i < width; ++i) lanes[i] += lanes[i + width];
    return lanes[0];
  }
}
/// Lane i of the register: i + first.
inline ri register_index(int first) {
  ri x;
  for (int i = 0; i < kRegisterLanes; ++i) x[i] = first + i;
  return x;
}
/// Copies D values into SB blocks of 16 lanes, zero-padded.
inline void load_blocks(const float* h, int D, int SB, vf* blocks) {
  float* dst = reinterpret_cast<float*>(blocks);
  std::memcpy(dst, h, sizeof(float) * D);
  std::memset(dst + D, 0, sizeof(float) * (16 * SB - D));
}
/// D values (from `src`, of which `avail` floats may be read) into SB blocks, lanes past D
/// zero. With the block count known at compile time (kSB > 0) and room to read whole blocks,
/// the copy is kSB fixed-size vector loads and a masked select per register of the last block
/// instead of a library call.
template <int kSB>
inline void load_padded(const float* src, size_t avail, int D, int SB, vf* blocks) {
  if (kSB > 0 && avail >= size_t(16 * kSB)) {
    for (int b = 0; b < kSB; ++b) std::memcpy(&blocks[b], src + 16 * b, sizeof(vf));
    Registers last = registers_of(blocks[kSB - 1]);
    const int kept = D - 16 * (kSB - 1);
    for (int i = 0; i < kStrips; ++i)
      last.part[i] = register_index(i * kRegisterLanes) < kept ? last.part[i] : rsplat(0.f);
    blocks[kSB - 1] = vector_of(last);
  } else {
    load_blocks(src, D, SB, blocks);
  }
}

/// exp(-p) for p in [0, 4.5] (the only range the blend needs), as 2^(-p log2 e): the integer
/// part goes into the exponent bits, the rest f in [-1/2, 1/2] through the degree-6 Taylor
/// polynomial of 2^f (|relative error| < 4e-7, well inside the tests' 1e-5).
__attribute__((always_inline)) inline rf exp_neg(rf p) {
  const rf t = p * -1.44269504f;                       // t in [-6.5, 0]
  const ri n = __builtin_convertvector(t - 0.5f, ri);  // truncation: round to nearest for t <= 0
  const rf f = t - __builtin_convertvector(n, rf);     // f in [-1/2, 1/2]
  rf q = rsplat(1.5403530e-4f);
  q = q * f + 1.3333558e-3f;
  q = q * f + 9.6181291e-3f;
  q = q * f + 5.5504109e-2f;
  q = q * f + 2.4022651e-1f;
  q = q * f + 6.9314718e-1f;
  q = q * f + 1.f;
  const ri bits = (n + 127) << 23;
  rf scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return q * scale;
}

/// One Gaussian over one strip row: the footprint rule of splat.h, lane-wise.
struct RowFootprint {
  rf dx, G, alpha;
  ri inside;   // within the ellipse and alpha >= 1/255
  ri clamped;  // alpha hit the 0.99 clamp
};

/// What the footprint of one Gaussian in one strip shares between its rows: the power
/// A dx^2 / 2 + B dx dy + C dy^2 / 2 is ax + (bx dy + C dy^2 / 2) with ax, bx per lane, so each
/// row costs one fused multiply-add and one add before the exponential. The forward and the
/// backward blend use this same function, so they make the same threshold decisions.
struct KeyTerms {
  rf dx, ax, bx;
  float v, half_C, opacity;
};

__attribute__((always_inline)) inline KeyTerms key_terms(const rf& px, float u, float v, float A, float B, float C,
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
  const rf power = k.ax + (k.bx * dy + k.half_C * (dy * dy));
  const ri in_ellipse = (power <= float(HS_MAX_POWER)) & (power >= 0.f);
  f.G = exp_neg(register_min(rsplat(float(HS_MAX_POWER)), register_max(rsplat(0.f), power)));
  const rf a = k.opacity * f.G;
  f.inside = in_ellipse & (a >= float(HS_ALPHA_MIN));
  f.clamped = a > float(HS_ALPHA_MAX);
  f.alpha = f.clamped ? rsplat(float(HS_ALPHA_MAX)) : a;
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
                                                        const TileBins& bins, uint64_t k, uint64_t end,
                                                        bool semantics) {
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
  if (semantics) prefetch_lines(&g.semantics[size_t(g.semantic_dims) * gi], g.semantic_dims);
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

/// Pixel x of each lane of strip s of the tile starting at column tx0.
inline rf strip_x(int tx0, int s) {
  rf x;
  for (int i = 0; i < kRegisterLanes; ++i) x[i] = float(tx0 + s * kRegisterLanes + i);
  return x;
}

/// The rows one key blends in one strip: the box's rows among the strip's `live` rows (bit r:
/// row r may still change), [y0, y1] in pixels, empty when y0 > y1.
struct RowRange {
  int y0, y1;
};
__attribute__((always_inline)) inline RowRange live_box_rows(const int32_t* box, int ty0, uint32_t live) {
  if (!live) return {1, 0};
  return {std::max(box[1], ty0 + __builtin_ctz(live)), std::min(box[3], ty0 + 31 - __builtin_clz(live))};
}

/// The strips [first, last] that a box (which overlaps the tile) reaches.
struct StripRange {
  int first, last;
};
__attribute__((always_inline)) inline StripRange box_strips(const int32_t* box, int tx0) {
  if constexpr (kStrips == 1) return {0, 0};
  return {std::max(box[0] - tx0, 0) / kRegisterLanes,
          std::min(box[2] - tx0, HS_TILE_SIZE - 1) / kRegisterLanes};
}

// ---- semantics on a sampled pixel set (RasterSettings::semantic_pixels) ----------------------
// The set is made of whole tiles (raster/semantic_pixels.h): the tiles in it are blended with
// their semantic channels, as in a full semantic render, the others as if the map had none.

/// The tiles of a set (`in`) and the others (`out`), each in tile order.
struct TileSplit {
  std::vector<int32_t> in, out;
};
inline TileSplit split_tiles(const raster::SemanticPixelSet& set, int tiles) {
  TileSplit split;
  for (int t = 0; t < tiles; ++t) (set.contains_tile(uint32_t(t)) ? split.in : split.out).push_back(t);
  return split;
}

/// The forward blend of the tiles in `tile_list` (every tile when null), with the semantic
/// block count fixed at compile time (kSB = 0: no semantics; kSB > 0: the embedding and its
/// accumulation stay in registers) or not (-1). Returns the pairs blended.
// One function of ~130 lines on purpose: it is the innermost loop of every render, and its
// row state (transmittance, accumulators, the staged key) must stay in vector registers across
// the key loop; the per-key set-up is already helpers (key_gaussian, box_strips, key_terms).
template <int kSB>
inline size_t blend_forward_impl(const GaussianView<float>& g, const Projected<float>& proj,
                                 const TileBins& bins, const CameraParams<float>& cam, int D,
                                 const std::vector<int32_t>* tile_list, ForwardImages<float>& out,
                                 int threads) {
  const int W = cam.width, H = cam.height, tiles_x = cam.tiles_x();
  const int tiles = tile_list ? int(tile_list->size()) : tiles_x * cam.tiles_y();
  const int SB = kSB >= 0 ? kSB : semantic_blocks(D);
  const size_t sem_values = size_t(g.semantic_dims) * g.count;
  size_t pairs = 0;

#pragma omp parallel num_threads(threads) reduction(+ : pairs)
  {
    // Per row r and strip s: transmittance, the blended outputs, the last contributor's
    // position, which lanes are done and how many Gaussians each blended.
    rf T[16][kStrips], rgb[3][16][kStrips], depth[16][kStrips], sil[16][kStrips];
    ri last[16][kStrips], done[16][kStrips], blended[16][kStrips];
    vf_buffer sem(size_t(HS_TILE_PIXELS) * SB);  // [pixel][channel block]
    vf_buffer h_dyn(kSB >= 0 ? 0 : SB);  // the Gaussian's embedding, padded
    vf h_fixed[kSB > 0 ? kSB : 1];
    vf* h_blocks = kSB >= 0 ? h_fixed : h_dyn.data();

#pragma omp for schedule(dynamic, 8)
    for (int ti = 0; ti < tiles; ++ti) {
      const int tile = tile_list ? (*tile_list)[size_t(ti)] : ti;
      const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
      const int rows = std::min(HS_TILE_SIZE, H - ty0);
      rf px[kStrips];
      uint32_t live_rows[kStrips];  // per strip: rows not yet all done (rows <= 16)
      for (int s = 0; s < kStrips; ++s) {
        px[s] = strip_x(tx0, s);
        const ri outside_image = px[s] >= float(W);  // lanes past the right edge never blend
        live_rows[s] = all(outside_image) ? 0 : (1u << rows) - 1;
        for (int r = 0; r < 16; ++r) {
          T[r][s] = rsplat(1.f);
          rgb[0][r][s] = rgb[1][r][s] = rgb[2][r][s] = depth[r][s] = sil[r][s] = rsplat(0.f);
          last[r][s] = blended[r][s] = rsplat_i(0);
          done[r][s] = outside_image;
        }
      }
      if constexpr (kSB != 0) std::fill(sem.begin(), sem.end(), splat(0.f));
      const auto any_live = [&] {
        uint32_t live = 0;
        for (int s = 0; s < kStrips; ++s) live |= live_rows[s];
        return live != 0;
      };

      const uint64_t begin = bins.tile_ranges[2 * tile], end = bins.tile_ranges[2 * tile + 1];
      for (uint64_t k = begin; k < end && any_live(); ++k) {
        prefetch_key(g, proj, bins, k, end, kSB != 0);
        const uint32_t gi = bins.slot_owner[bins.slots[k]];
        const int32_t* box = &proj.pixel_box[4 * gi];
        // Strips outside the box, and rows outside it or already done, need no footprint.
        const StripRange strips = box_strips(box, tx0);
        RowRange range[kStrips];
        bool any_rows = false;
        for (int s = strips.first; s <= strips.last; ++s) {
          range[s] = live_box_rows(box, ty0, live_rows[s]);
          any_rows |= range[s].y0 <= range[s].y1;
        }
        if (!any_rows) continue;
        const KeyGaussian kg = key_gaussian(g, proj, gi);
        const float z = kg.z;
        const float* c = kg.c;
        if constexpr (kSB != 0) {
          const size_t at = size_t(g.semantic_dims) * gi;
          load_padded<kSB>(g.semantics + at, sem_values - at, D, SB, h_blocks);
        }
        const ri position = rsplat_i(int32_t(k - begin) + 1);

        for (int s = strips.first; s <= strips.last; ++s) {
          const int y0 = range[s].y0, y1 = range[s].y1;
          if (y0 > y1) continue;
          const KeyTerms kt = key_terms(px[s], kg.u, kg.v, kg.A, kg.B, kg.C, kg.o);
          // All footprints first: the rows are independent, so their exp chains overlap.
          RowFootprint f_rows[HS_TILE_SIZE];
          for (int py = y0; py <= y1; ++py) f_rows[py - y0] = footprint(kt, float(py));
          for (int py = y0; py <= y1; ++py) {
            const int r = py - ty0;
            const RowFootprint& f = f_rows[py - y0];
            const ri ok = f.inside & ~done[r][s];
            if (!any(ok)) continue;
            const rf next_T = T[r][s] * (1.f - f.alpha);
            const ri saturates = ok & (next_T < float(HS_T_MIN));
            const ri contributes = ok & ~saturates;
            const rf w = contributes ? f.alpha * T[r][s] : rsplat(0.f);
            rgb[0][r][s] += c[0] * w;
            rgb[1][r][s] += c[1] * w;
            rgb[2][r][s] += c[2] * w;
            depth[r][s] += z * w;
            sil[r][s] += w;
            if constexpr (kSB != 0) {
              for (uint32_t bits = register_bits(contributes); bits; bits &= bits - 1) {
                const int lane = __builtin_ctz(bits);
                const float wi = w[lane];
                vf* acc = &sem[size_t(r * 16 + s * kRegisterLanes + lane) * SB];
                add_scaled_blocks(acc, h_blocks, wi, SB);
              }
            }
            T[r][s] = contributes ? next_T : T[r][s];
            last[r][s] = contributes ? position : last[r][s];
            blended[r][s] -= contributes;  // masks are -1
            if (any(saturates)) {
              done[r][s] |= saturates;
              if (all(done[r][s])) live_rows[s] &= ~(1u << r);
            }
          }
        }
      }

      const int lanes = std::min(HS_TILE_SIZE, W - tx0);
      for (int r = 0; r < rows; ++r) {
        const int py = ty0 + r;
        for (int i = 0; i < lanes; ++i) {
          const int x = tx0 + i, s = i / kRegisterLanes, lane = i % kRegisterLanes;
          for (int ch = 0; ch < 3; ++ch) out.color.at(x, py, ch) = rgb[ch][r][s][lane];
          out.depth.at(x, py) = depth[r][s][lane];
          out.silhouette.at(x, py) = sil[r][s][lane];
          out.final_T.at(x, py) = T[r][s][lane];
          out.last_index.at(x, py) = last[r][s][lane];
          pairs += size_t(blended[r][s][lane]);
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
  return pairs;
}

/// The forward blend of `tile_list` (null: every tile) with D semantic channels.
inline size_t blend_forward_tiles(const GaussianView<float>& g, const Projected<float>& proj,
                                  const TileBins& bins, const CameraParams<float>& cam, int D,
                                  const std::vector<int32_t>* tile_list, ForwardImages<float>& out,
                                  int threads) {
  switch (semantic_blocks(D)) {
    case 0: return blend_forward_impl<0>(g, proj, bins, cam, D, tile_list, out, threads);
    case 1: return blend_forward_impl<1>(g, proj, bins, cam, D, tile_list, out, threads);
    case 2: return blend_forward_impl<2>(g, proj, bins, cam, D, tile_list, out, threads);
    case 3: return blend_forward_impl<3>(g, proj, bins, cam, D, tile_list, out, threads);
    case 4: return blend_forward_impl<4>(g, proj, bins, cam, D, tile_list, out, threads);
    default: return blend_forward_impl<-1>(g, proj, bins, cam, D, tile_list, out, threads);
  }
}

inline void blend_forward_rows(const GaussianView<float>& g, const Projected<float>& proj,
                               const TileBins& bins, const CameraParams<float>& cam,
                               bool render_semantics, const raster::SemanticPixelSet& semantic_pixels,
                               ForwardImages<float>& out, int threads) {
  const int D = render_semantics ? g.semantic_dims : 0;
  if (D && !semantic_pixels.every_pixel()) {  // the set's tiles with semantics, the others without
    const TileSplit split = split_tiles(semantic_pixels, cam.tiles_x() * cam.tiles_y());
    out.pairs = blend_forward_tiles(g, proj, bins, cam, D, &split.in, out, threads) +
                blend_forward_tiles(g, proj, bins, cam, 0, &split.out, out, threads);
    return;
  }
  out.pairs = blend_forward_tiles(g, proj, bins, cam, D, nullptr, out, threads);
}

/// Bit r set where position < last[r] (16 rows).
__attribute__((always_inline)) inline uint32_t rows_before(int32_t position, const int32_t* last) {
  uint32_t bits = 0;
  for (int j = 0; j < kStrips; ++j) {
    ri l;
    std::memcpy(&l, last + j * kRegisterLanes, sizeof l);
    bits |= register_bits(rsplat_i(position) < l) << (j * kRegisterLanes);
  }
  return bits;
}

/// The backward blend of the tiles in `tile_list` (every tile when null); kSB as in
/// blend_forward_impl (here: blocks of the channels with a gradient).
// One function of ~200 lines on purpose: a split of its key loop into helpers for the
// transmittance walk, the suffix sums and the adjoint was measured 5-20 % slower (the row
// vectors spilled to memory between the calls), and this loop is half of a mapping iteration.
// The adjoint's rules are written beside each step; vjp.h holds the per-Gaussian ones.
template <int kSB>
inline void blend_backward_impl(const GaussianView<float>& g, const Projected<float>& proj,
                                const TileBins& bins, const CameraParams<float>& cam, int DS,
                                const std::vector<int32_t>* tile_list, const Image<float>& final_T,
                                const Image<int32_t>& last_index, const GradImages<float>& grad, bool has_color, bool has_depth,
                                bool has_sil, BlendRecords<float>& records, int threads) {
  const int W = cam.width, H = cam.height, tiles_x = cam.tiles_x();
  const int tiles = tile_list ? int(tile_list->size()) : tiles_x * cam.tiles_y();
  // With semantics (kSB != 0) every tile here is in the semantic pixel set: every slot of it
  // has a semantic row.
  const auto semantic_record = [&](uint32_t slot) {
    return records.semantics.data() + size_t(records.semantic_row[slot]) * size_t(DS);
  };
  const size_t sem_values = size_t(g.semantic_dims) * g.count;

#pragma omp parallel num_threads(threads)
  {
    // Per row r and strip s: T, and P = sum_k dL/dO_k s_k, the suffix sums already weighted by
    // the output gradient, so that dL/da_i = T_i q_i - P / (1 - a_i) with q_i = sum_k dL/dO_k f_ik.
    rf T[16][kStrips], P[16][kStrips], dl_rgb[3][16][kStrips], dl_depth[16][kStrips],
        dl_sil[16][kStrips];
    ri last[16][kStrips];
    alignas(64) int32_t row_last[kStrips][16];  // the largest last index of each strip row
    const int SB = kSB >= 0 ? kSB : semantic_blocks(DS);
    vf_buffer dl_sem(size_t(HS_TILE_PIXELS) * SB);  // [pixel][channel block]
    vf_buffer dyn(kSB >= 0 ? 0 : 2 * SB);
    vf fixed[2 * (kSB > 0 ? kSB : 1)];
    vf* h_blocks = kSB >= 0 ? fixed : dyn.data();
    vf* acc_sem = h_blocks + SB;

#pragma omp for schedule(dynamic, 8)
    for (int ti = 0; ti < tiles; ++ti) {
      const int tile = tile_list ? (*tile_list)[size_t(ti)] : ti;
      const uint64_t begin = bins.tile_ranges[2 * tile], end = bins.tile_ranges[2 * tile + 1];
      if (begin == end) continue;
      const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
      const int rows = std::min(HS_TILE_SIZE, H - ty0);
      const int lanes = std::min(HS_TILE_SIZE, W - tx0);
      rf px[kStrips];
      for (int s = 0; s < kStrips; ++s) px[s] = strip_x(tx0, s);
      int32_t tile_last = 0;
      for (int r = 0; r < 16; ++r) {
        for (int s = 0; s < kStrips; ++s) {
          T[r][s] = P[r][s] = dl_rgb[0][r][s] = dl_rgb[1][r][s] = dl_rgb[2][r][s] = dl_depth[r][s] =
              dl_sil[r][s] = rsplat(0.f);
          last[r][s] = rsplat_i(0);  // lanes past the image edge keep last = 0: never contribute
          row_last[s][r] = 0;
        }
        if (r >= rows) continue;
        const int py = ty0 + r;
        if constexpr (kSB != 0)
          for (int i = 0; i < 16; ++i)
            for (int b = 0; b < SB; ++b) dl_sem[size_t(r * 16 + i) * SB + b] = splat(0.f);
        for (int i = 0; i < lanes; ++i) {
          const int x = tx0 + i, s = i / kRegisterLanes, lane = i % kRegisterLanes;
          T[r][s][lane] = final_T.at(x, py);
          last[r][s][lane] = last_index.at(x, py);
          row_last[s][r] = std::max(row_last[s][r], last[r][s][lane]);
          if (has_color)
            for (int ch = 0; ch < 3; ++ch) dl_rgb[ch][r][s][lane] = grad.color->at(x, py, ch);
          if (has_depth) dl_depth[r][s][lane] = grad.depth->at(x, py);
          if (has_sil) dl_sil[r][s][lane] = grad.silhouette->at(x, py);
          if constexpr (kSB != 0) {
            const float* src = &grad.semantics->at(x, py, 0);
            load_padded<kSB>(src, size_t(grad.semantics->data.data() + grad.semantics->data.size() - src),
                             DS, SB, &dl_sem[size_t(r * 16 + i) * SB]);
          }
        }
        for (int s = 0; s < kStrips; ++s) tile_last = std::max(tile_last, row_last[s][r]);
      }

      // Keys past every pixel's last contributor touch nothing: their records are zero.
      const uint64_t live_end = begin + std::min<uint64_t>(end - begin, uint64_t(tile_last));
      for (uint64_t k = live_end; k < end; ++k) {
        float* rec = &records.fixed[size_t(bins.slots[k]) * kRecordFixed];
        std::fill(rec, rec + kRecordFixed, 0.f);
        if constexpr (kSB != 0) std::fill_n(semantic_record(bins.slots[k]), DS, 0.f);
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
        float* rec = &records.fixed[size_t(slot) * kRecordFixed];
        float* rs = kSB != 0 ? semantic_record(slot) : nullptr;
        const int32_t key_position = int32_t(k - begin);  // contributes where position < last
        const ri position = rsplat_i(key_position);
        // Strips outside the box, and rows whose pixels all stopped before this key, need no
        // footprint.
        const int32_t* box = &proj.pixel_box[4 * gi];
        const StripRange strips = box_strips(box, tx0);
        RowRange range[kStrips];
        bool any_rows = false;
        for (int s = strips.first; s <= strips.last; ++s) {
          range[s] = live_box_rows(box, ty0, rows_before(key_position, row_last[s]));
          any_rows |= range[s].y0 <= range[s].y1;
        }
        if (!any_rows) {
          std::fill(rec, rec + kRecordFixed, 0.f);
          if constexpr (kSB != 0) std::fill_n(rs, DS, 0.f);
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

        for (int s = strips.first; s <= strips.last; ++s) {
          const int y0 = range[s].y0, y1 = range[s].y1;
          if (y0 > y1) continue;
          const KeyTerms kt = key_terms(px[s], kg.u, v, A, B, C, kg.o);
          RowFootprint f_rows[HS_TILE_SIZE];
          for (int py = y0; py <= y1; ++py) f_rows[py - y0] = footprint(kt, float(py));
          for (int py = y0; py <= y1; ++py) {
            const int r = py - ty0;
            const RowFootprint& f = f_rows[py - y0];
            const ri ok = f.inside & (position < last[r][s]);
            if (!any(ok)) continue;
            touched = true;
            // One division for both quotients by 1 - a (a vector division is the slowest
            // instruction of the loop; a <= 0.99 keeps the reciprocal well conditioned).
            const rf inv_one_minus_alpha = 1.f / (1.f - f.alpha);
            const rf T_i = ok ? T[r][s] * inv_one_minus_alpha : T[r][s];
            const rf w = ok ? f.alpha * T_i : rsplat(0.f);
            const uint32_t ok_bits = kSB != 0 ? register_bits(ok) : 0;

            // q = sum_k dL/dO_k f_k; the semantic part is a dot product per pixel.
            rf q = dl_rgb[0][r][s] * c[0] + dl_rgb[1][r][s] * c[1] + dl_rgb[2][r][s] * c[2] +
                   dl_depth[r][s] * z + dl_sil[r][s];
            if constexpr (kSB != 0) {
              alignas(64) float q_sem[kRegisterLanes] = {};
              for (uint32_t bits = ok_bits; bits; bits &= bits - 1) {
                const int lane = __builtin_ctz(bits);
                const vf* dl = &dl_sem[size_t(r * 16 + s * kRegisterLanes + lane) * SB];
                vf dot = dl[0] * h_blocks[0];
                for (int b = 1; b < SB; ++b) dot += dl[b] * h_blocks[b];
                q_sem[lane] = sum(dot);
              }
              rf qs;
              std::memcpy(&qs, q_sem, sizeof qs);
              q += qs;
            }
            const rf dL_dalpha = ok ? T_i * q - P[r][s] * inv_one_minus_alpha : rsplat(0.f);
            P[r][s] += w * q;
            T[r][s] = T_i;

            acc_r += w * dl_rgb[0][r][s];
            acc_g += w * dl_rgb[1][r][s];
            acc_b += w * dl_rgb[2][r][s];
            acc_z += w * dl_depth[r][s];
            if constexpr (kSB != 0) {
              for (uint32_t bits = ok_bits; bits; bits &= bits - 1) {  // dL/dh += w dL/dH
                const int lane = __builtin_ctz(bits);
                const float wi = w[lane];
                const vf* dl = &dl_sem[size_t(r * 16 + s * kRegisterLanes + lane) * SB];
                add_scaled_blocks(acc_sem, dl, wi, SB);
              }
            }

            // alpha = o G, G = exp(-power); a clamped alpha passes no gradient.
            const rf g_alpha = f.clamped ? rsplat(0.f) : dL_dalpha;
            acc_o += g_alpha * f.G;
            const rf dL_dpower = -g_alpha * f.alpha;
            const float dy = v - float(py);
            acc_mx += dL_dpower * (A * f.dx + B * dy);
            acc_my += dL_dpower * (C * dy + B * f.dx);
            acc_A += dL_dpower * 0.5f * f.dx * f.dx;
            acc_B += dL_dpower * f.dx * dy;
            acc_C += dL_dpower * (0.5f * dy * dy);
          }
        }

        // Each slot is written exactly once.
        if (!touched) {
          std::fill(rec, rec + kRecordFixed, 0.f);
          if constexpr (kSB != 0) std::fill_n(rs, DS, 0.f);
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
        if constexpr (kSB != 0) {
          for (int b = 0; b + 1 < SB; ++b) std::memcpy(rs + 16 * b, &acc_sem[b], sizeof(vf));
          for (int d = 16 * (SB - 1); d < DS; ++d) rs[d] = acc_sem[SB - 1][d - 16 * (SB - 1)];
        }
      }
    }
  }
}

/// The backward blend of `tile_list` (null: every tile) with DS semantic channels.
inline void blend_backward_tiles(const GaussianView<float>& g, const Projected<float>& proj,
                                 const TileBins& bins, const CameraParams<float>& cam, int DS,
                                 const std::vector<int32_t>* tile_list, const Image<float>& final_T,
                                 const Image<int32_t>& last_index, const GradImages<float>& grad, bool has_color,
                                 bool has_depth, bool has_sil, BlendRecords<float>& records, int threads) {
#define HS_BACKWARD(kSB)                                                                            \
  return blend_backward_impl<kSB>(g, proj, bins, cam, DS, tile_list, final_T, last_index, grad, has_color, \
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

inline void blend_backward_rows(const GaussianView<float>& g, const Projected<float>& proj,
                                const TileBins& bins, const CameraParams<float>& cam,
                                bool semantics_rendered, const raster::SemanticPixelSet& semantic_pixels,
                                const Image<float>& final_T, const Image<int32_t>& last_index,
                                const GradImages<float>& grad, BlendRecords<float>& records,
                                int threads) {
  const int D = semantics_rendered ? g.semantic_dims : 0;
  const auto present = [](const Image<float>* im) { return im && !im->empty(); };
  const bool has_color = present(grad.color), has_depth = present(grad.depth),
             has_sil = present(grad.silhouette), has_sem = D && present(grad.semantics);
  const int DS = has_sem ? D : 0;  // semantic channels with a gradient
  records.fixed.resize(bins.keys.size() * size_t(kRecordFixed));
  records.semantic_dims = DS;
  const size_t semantic_rows =
      DS ? assign_semantic_rows(bins, cam, semantic_pixels, records.semantic_row, threads) : 0;
  records.semantics.resize(semantic_rows * size_t(DS));
  if (DS && !semantic_pixels.every_pixel()) {  // the set's tiles with semantics, the others without
    const TileSplit split = split_tiles(semantic_pixels, cam.tiles_x() * cam.tiles_y());
    blend_backward_tiles(g, proj, bins, cam, DS, &split.in, final_T, last_index, grad, has_color, has_depth,
                         has_sil, records, threads);
    blend_backward_tiles(g, proj, bins, cam, 0, &split.out, final_T, last_index, grad, has_color, has_depth,
                         has_sil, records, threads);
    return;
  }
  blend_backward_tiles(g, proj, bins, cam, DS, nullptr, final_T, last_index, grad, has_color, has_depth, has_sil,
                       records, threads);
}

// The entry points blend_dispatch.cpp calls, one pair per compiled instruction set.
void forward(const GaussianView<float>& g, const Projected<float>& proj, const TileBins& bins,
             const CameraParams<float>& cam, bool render_semantics,
             const raster::SemanticPixelSet& semantic_pixels, ForwardImages<float>& out, int threads) {
  blend_forward_rows(g, proj, bins, cam, render_semantics, semantic_pixels, out, threads);
}

void backward(const GaussianView<float>& g, const Projected<float>& proj, const TileBins& bins,
              const CameraParams<float>& cam, bool semantics_rendered,
              const raster::SemanticPixelSet& semantic_pixels, const Image<float>& final_T,
              const Image<int32_t>& last_index, const GradImages<float>& grad,
              BlendRecords<float>& records, int threads) {
  blend_backward_rows(g, proj, bins, cam, semantics_rendered, semantic_pixels, final_T, last_index,
                      grad, records, threads);
}

}  // namespace hierslam::cpu::HS_SIMD_NAMESPACE
