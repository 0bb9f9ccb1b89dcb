/* The C reference backprojector of BENCHMARKS.md "Backprojection against C": the same job
 * as `twin bench imaging` (100 x 100 x 60 voxels at 5 mm centred 0.5 m in front of a
 * 0.6 m x 0.6 m square of 2000 pulses, Tx and Rx 8 cm apart, 1024 samples at 8-12 GHz
 * upsampled 8x), written the way a careful C programmer would: f32 structure of arrays,
 * voxels in blocks of 512 sharing each pulse's table, the pulse loop outside the
 * vectorised voxel loop, linear interpolation of the complex range profile and the phase
 * exp(j 2 pi f0 tau) by sinf (libmvec's 8-lane AVX2 sinf: gcc vectorises it with
 * -ffast-math), OpenMP over blocks. Build and run with run.sh (gcc -O3 -march=native
 * -ffast-math -fopenmp). Range compression is not timed here (random tables stand for the
 * range profiles); twin's figure includes it. Prints voxel-pulse updates per second of
 * each variant: "plain" (the phase by sinf per voxel) and "tuned" (the tables carry
 * their bins' phase, twin's identity; the tables' building timed), with checksums for
 * run-to-run identity (the two variants reference their tables differently). */
#define _GNU_SOURCE
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define C0 299792458.0

#define BLOCK 512

/* Tx -> voxel -> Rx path length (m). */
static inline float two_way_m(float x, float y, float z, const float *restrict tx,
                              const float *restrict rx) {
  float ax = x - tx[0], ay = y - tx[1], az = z - tx[2];
  float bx = x - rx[0], by = y - rx[1], bz = z - rx[2];
  return sqrtf(ax * ax + ay * ay + az * az) + sqrtf(bx * bx + by * by + bz * bz);
}

/* One pulse over one block of n voxels: accumulate into (are, aim). */
static void pulse(int n, const float *restrict vx, const float *restrict vy,
                  const float *restrict vz, const float *restrict tx, const float *restrict rx,
                  const float *restrict pr, const float *restrict pi, int bins,
                  float inv_c_dtau, float w0, float *restrict are, float *restrict aim) {
#pragma omp simd
  for (int j = 0; j < n; j++) {
    float d = two_way_m(vx[j], vy[j], vz[j], tx, rx);
    float x = d * inv_c_dtau;
    int i = (int)x;
    float u = x - (float)i;
    i = i < bins - 1 ? i : bins - 2;
    float pre = pr[i] + u * (pr[i + 1] - pr[i]);
    float pim = pi[i] + u * (pi[i + 1] - pi[i]);
    /* cos as a shifted sin: gcc would fuse sinf and cosf into sincosf, which libmvec
     * cannot vectorise (pointer outputs). */
    float sn = sinf(w0 * d), cs = sinf(w0 * d + 1.57079632679f);
    are[j] += pre * cs - pim * sn;
    aim[j] += pre * sn + pim * cs;
  }
}

/* The tuned variant: the tables carry the phase of their bins, m_i = e_i (q_i + q_{i+1}) / 2
 * and d_i = e_i (q_{i+1} - q_i) with e_i = exp(j 2 pi fc (i + 1/2) dtau), so each voxel
 * needs only exp(j phi u) of its offset u in [-1/2, 1/2] from the bin centre (phi = 2 pi fc
 * dtau): the identity of twin's backprojector (radar-model/src/backprojection.rs). */
static void pulse_tuned(int n, const float *restrict vx, const float *restrict vy,
                        const float *restrict vz, const float *restrict tx,
                        const float *restrict rx, const float *restrict md, int bins,
                        float inv_c_dtau, float phi, float *restrict are,
                        float *restrict aim) {
#pragma omp simd
  for (int j = 0; j < n; j++) {
    float d = two_way_m(vx[j], vy[j], vz[j], tx, rx);
    float x = d * inv_c_dtau;
    int i = (int)x;
    float u = x - (float)i - 0.5f;
    i = i < bins - 1 ? i : bins - 2;
    /* One bin's (m_re, m_im, d_re, d_im) in one 16-byte slot: one cache line a voxel. */
    float pre = md[4 * i] + u * md[4 * i + 2], pim = md[4 * i + 1] + u * md[4 * i + 3];
    float a = phi * u, a2 = a * a;
    /* |a| <= pi/4: Taylor to a^7 / a^6 (error < 4e-7). */
    float sn = a * (1.0f - a2 * (1.0f / 6 - a2 * (1.0f / 120 - a2 * (1.0f / 5040))));
    float cs = 1.0f - a2 * (0.5f - a2 * (1.0f / 24 - a2 * (1.0f / 720)));
    are[j] += pre * cs - pim * sn;
    aim[j] += pre * sn + pim * cs;
  }
}

int main(int argc, char **argv) {
  const int nx = 60, ny = 100, nz = 100, pulses = argc > 1 ? atoi(argv[1]) : 2000;
  const int samples = 1024, up = 8, bins = samples * up;
  const double f0 = 6e9, bw = 4e9;
  const double dtau = 1.0 / (bw * up * (double)samples / (samples - 1)); /* delay step (s) */
  const double v = 0.005;
  const int nvox = nx * ny * nz;
  float *vx = malloc(sizeof(float) * nvox), *vy = malloc(sizeof(float) * nvox),
        *vz = malloc(sizeof(float) * nvox);
  for (int k = 0, iz = 0; iz < nz; iz++)
    for (int iy = 0; iy < ny; iy++)
      for (int ix = 0; ix < nx; ix++, k++) {
        vx[k] = (float)(0.5 - 0.5 * v * nx + v * ix);
        vy[k] = (float)(-0.5 * v * ny + v * iy);
        vz[k] = (float)(-0.5 * v * nz + v * iz);
      }
  /* Per pulse: antenna positions and a complex table (real and imaginary parts apart). */
  int side = (int)ceil(sqrt((double)pulses));
  float *tx = malloc(sizeof(float) * 3 * pulses), *rx = malloc(sizeof(float) * 3 * pulses);
  float *tre = malloc(sizeof(float) * (size_t)bins * pulses);
  float *tim = malloc(sizeof(float) * (size_t)bins * pulses);
  uint64_t s = 0x9e3779b97f4a7c15ull;
  for (int k = 0; k < pulses; k++) {
    double y = -0.3 + 0.6 * (k % side) / side, z = -0.3 + 0.6 * (k / side) / side;
    tx[3 * k] = 0.0f, tx[3 * k + 1] = (float)(y - 0.04), tx[3 * k + 2] = (float)z;
    rx[3 * k] = 0.0f, rx[3 * k + 1] = (float)(y + 0.04), rx[3 * k + 2] = (float)z;
    for (int m = 0; m < 2 * bins; m++) {
      s ^= s << 13, s ^= s >> 7, s ^= s << 17;
      float r = (float)((double)(s >> 11) / 9007199254740992.0 - 0.5);
      (m % 2 ? tim : tre)[(size_t)k * bins + m / 2] = r;
    }
  }
  float *ore = calloc(nvox, sizeof(float)), *oim = calloc(nvox, sizeof(float));
  const float inv_c_dtau = (float)(1.0 / (C0 * dtau)), w0 = (float)(2.0 * M_PI * f0 / C0);
  double t0 = omp_get_wtime();
#pragma omp parallel for schedule(static)
  for (int b = 0; b < nvox; b += BLOCK) {
    int n = nvox - b < BLOCK ? nvox - b : BLOCK;
    float are[BLOCK], aim[BLOCK];
    for (int j = 0; j < BLOCK; j++) are[j] = 0.0f, aim[j] = 0.0f;
    for (int k = 0; k < pulses; k++)
      pulse(n, vx + b, vy + b, vz + b, tx + 3 * k, rx + 3 * k, tre + (size_t)k * bins,
            tim + (size_t)k * bins, bins, inv_c_dtau, w0, are, aim);
    for (int j = 0; j < n; j++) ore[b + j] = are[j], oim[b + j] = aim[j];
  }
  double dt = omp_get_wtime() - t0;
  /* The tuned variant, its per-pulse tables built inside the timed region. */
  const double fc = f0 + 0.5 * bw;
  float *md = malloc(sizeof(float) * 4 * (size_t)bins * pulses);
  float *tre2 = calloc(nvox, sizeof(float)), *tim2 = calloc(nvox, sizeof(float));
  double t1 = omp_get_wtime();
#pragma omp parallel for schedule(static)
  for (int k = 0; k < pulses; k++) {
    const float *pr = tre + (size_t)k * bins, *pi = tim + (size_t)k * bins;
    for (int i = 0; i + 1 < bins; i++) {
      double ph = 2.0 * M_PI * fc * (i + 0.5) * dtau, c = cos(ph), sn = sin(ph);
      double sr = 0.5 * (pr[i] + pr[i + 1]), si = 0.5 * (pi[i] + pi[i + 1]);
      double gr = pr[i + 1] - pr[i], gi = pi[i + 1] - pi[i];
      float *o = md + 4 * ((size_t)k * bins + i);
      o[0] = (float)(c * sr - sn * si), o[1] = (float)(c * si + sn * sr);
      o[2] = (float)(c * gr - sn * gi), o[3] = (float)(c * gi + sn * gr);
    }
  }
  const float phi = (float)(2.0 * M_PI * fc * dtau);
#pragma omp parallel for schedule(static)
  for (int b = 0; b < nvox; b += BLOCK) {
    int n = nvox - b < BLOCK ? nvox - b : BLOCK;
    float are[BLOCK], aim[BLOCK];
    for (int j = 0; j < BLOCK; j++) are[j] = 0.0f, aim[j] = 0.0f;
    for (int k = 0; k < pulses; k++) {
      pulse_tuned(n, vx + b, vy + b, vz + b, tx + 3 * k, rx + 3 * k,
                  md + 4 * (size_t)k * bins, bins, inv_c_dtau, phi, are, aim);
    }
    for (int j = 0; j < n; j++) tre2[b + j] = are[j], tim2[b + j] = aim[j];
  }
  double dt2 = omp_get_wtime() - t1;
  double sum = 0;
  for (int k = 0; k < nvox; k++) sum += hypot(ore[k], oim[k]);
  double sum2 = 0;
  for (int k = 0; k < nvox; k++) sum2 += hypot(tre2[k], tim2[k]);
  printf("{\"plain\": {\"voxel_pulse_per_s\": %.4e, \"seconds\": %.3f, \"checksum\": %.6e}, "
         "\"tuned\": {\"voxel_pulse_per_s\": %.4e, \"seconds\": %.3f, \"checksum\": %.6e}, "
         "\"threads\": %d}\n",
         (double)nvox * pulses / dt, dt, sum, (double)nvox * pulses / dt2, dt2, sum2,
         omp_get_max_threads());
  return 0;
}
