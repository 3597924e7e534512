/* The clock and a few latencies of this machine's cores, as chains of dependent
 * instructions: a one-off probe for experiments/speed/README.md (ninth pass), not part of
 * the product. An add is 4 cycles on Skylake-SP, so its time gives the clock the kernel runs
 * at (scalar, 256-bit and 512-bit, to see any AVX-512 clock drop); the divisions' times give
 * their latencies in ns.
 *
 *   gcc -O2 -o /tmp/freq experiments/speed/probes/freq.c && /tmp/freq
 */
#include <stdio.h>
#include <time.h>
static double now(){struct timespec t;clock_gettime(CLOCK_MONOTONIC,&t);return t.tv_sec+t.tv_nsec*1e-9;}
#define N 100000000L
#define LOOP(name, ins, unroll) double name(){ double t=now(); for(long i=0;i<N;i++){ __asm__ volatile(ins ins ins ins ins ins ins ins ::: "xmm0","xmm1"); } return now()-t; }
LOOP(s,  "vaddss %%xmm1,%%xmm0,%%xmm0\n",8)
LOOP(y,  "vaddps %%ymm1,%%ymm0,%%ymm0\n",8)
LOOP(z,  "vaddps %%zmm1,%%zmm0,%%zmm0\n",8)
LOOP(zf, "vfmadd231ps %%zmm1,%%zmm1,%%zmm0\n",8)
LOOP(yd, "vdivps %%ymm1,%%ymm0,%%ymm0\n",8)
LOOP(zd, "vdivps %%zmm1,%%zmm0,%%zmm0\n",8)
LOOP(sd, "vdivss %%xmm1,%%xmm0,%%xmm0\n",8)
int main(){ __asm__ volatile("vxorps %%zmm0,%%zmm0,%%zmm0\n vxorps %%zmm1,%%zmm1,%%zmm1":::"xmm0","xmm1");
 for(int r=0;r<3;r++){ double ts=s(), tz=z(), ty=y(), tzf=zf(), tyd=yd(), tzd=zd(), tsd=sd();
 double k=8.0*N;
 printf("ns per dependent op: addss %.3f  add ymm %.3f  add zmm %.3f  fma zmm %.3f | div: ss %.3f ymm %.3f zmm %.3f\n", ts/k*1e9, ty/k*1e9, tz/k*1e9, tzf/k*1e9, tsd/k*1e9, tyd/k*1e9, tzd/k*1e9);} }
