// Peak f32 FMA throughput of this CPU, the denominator of docs/PERFORMANCE.md's ceiling:
// 12 independent accumulator chains of vfmadd (AVX-512, 16 lanes; AVX2, 8 lanes), enough to
// cover the FMA latency (4 cycles) on two ports. Rates are given per wall second and per CPU
// second of the threads (the latter is not diluted by other jobs on a shared machine).
// Not built by cargo:  gcc -O3 -funroll-all-loops -pthread peak_fma.c -o peak_fma
//                      ./peak_fma THREADS [ITERATIONS]
#include <immintrin.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <pthread.h>
static double now(){struct timespec t;clock_gettime(CLOCK_MONOTONIC,&t);return t.tv_sec+t.tv_nsec*1e-9;}
static double cpu(){struct timespec t;clock_gettime(CLOCK_THREAD_CPUTIME_ID,&t);return t.tv_sec+t.tv_nsec*1e-9;}
static double cpu_s[8]; static int tid_next=0;
#define N 12
static long iters=200000000;
static volatile float sink;
__attribute__((target("avx512f"))) static void* k512(void*a){ double c0=cpu();
  __m512 acc[N]; for(int i=0;i<N;i++) acc[i]=_mm512_set1_ps(i*0.001f);
  __m512 x=_mm512_set1_ps(0.9999f), y=_mm512_set1_ps(1e-7f);
  for(long it=0;it<iters;it++){ for(int i=0;i<N;i++) acc[i]=_mm512_fmadd_ps(acc[i],x,y); }
  __m512 s=acc[0]; for(int i=1;i<N;i++) s=_mm512_add_ps(s,acc[i]); float o[16]; _mm512_storeu_ps(o,s); sink=o[0]; cpu_s[__sync_fetch_and_add(&tid_next,1)]=cpu()-c0; return 0;}
__attribute__((target("avx2,fma"))) static void* k256(void*a){ double c0=cpu();
  __m256 acc[N]; for(int i=0;i<N;i++) acc[i]=_mm256_set1_ps(i*0.001f);
  __m256 x=_mm256_set1_ps(0.9999f), y=_mm256_set1_ps(1e-7f);
  for(long it=0;it<iters;it++){ for(int i=0;i<N;i++) acc[i]=_mm256_fmadd_ps(acc[i],x,y); }
  __m256 s=acc[0]; for(int i=1;i<N;i++) s=_mm256_add_ps(s,acc[i]); float o[8]; _mm256_storeu_ps(o,s); sink=o[0]; cpu_s[__sync_fetch_and_add(&tid_next,1)]=cpu()-c0; return 0;}
int main(int argc,char**argv){
  int threads=argc>1?atoi(argv[1]):1; iters=argc>2?atol(argv[2]):iters;
  for(int w=0;w<2;w++){ void*(*k)(void*)= w?k256:k512; int lanes=w?8:16;
    pthread_t t[8]; double s=now(); for(int i=0;i<threads;i++) pthread_create(&t[i],0,k,0); for(int i=0;i<threads;i++) pthread_join(t[i],0); double e=now()-s;
    double flop=2.0*lanes*N*(double)iters*threads; double cs=0; for(int i=0;i<threads;i++) cs+=cpu_s[i]; tid_next=0;
    printf("%s threads=%d wall %.1f GFLOP/s (%.2f s), per CPU-second %.1f GFLOP/s per core\n", w?"avx2-fma":"avx512", threads, flop/e/1e9, e, flop/cs/1e9);}
}
