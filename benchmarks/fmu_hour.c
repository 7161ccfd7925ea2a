/* An hour of flight through the native FMU, as a hardware-in-the-loop rig drives it (issue 26
 * Build 6): communication steps of H seconds, every input changed at every step, every output
 * read after it.  Per step the wall time and this thread's CPU time of (set inputs, doStep, get
 * outputs); the resident memory every 10 s of simulated time.  Run by benchmarks/fmu_hour.py.
 *
 *   fmu_hour VERSION DIR ID TOKEN SECONDS H VR_CONTROL VR_THRUST VR_WIND_DOWN VR_OUT...
 *
 * The inputs: the control at its trim value + 0.01 rad sin(2 pi 0.5 t), the thrust at its trim
 * value (1 + 0.05 sin(2 pi 0.2 t)), an updraft of 0.2 m/s sin(2 pi 0.1 t).  Prints JSON. */
#define _POSIX_C_SOURCE 200809L
#include "fmi_host.h"

#include <time.h>
#include <unistd.h>

static double now(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static long rss_kb(void)
{
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f) return -1;
    if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = -1;
    fclose(f);
    return resident < 0 ? -1 : resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double quantile(const double *sorted, long n, double q)
{
    long k = (long)(q * (double)(n - 1) + 0.5);
    return sorted[k < 0 ? 0 : k >= n ? n - 1 : k];
}

int main(int argc, char **argv)
{
    if (argc < 11) {
        fprintf(stderr, "usage: fmu_hour VERSION DIR ID TOKEN SECONDS H VR_CONTROL VR_THRUST VR_WIND_DOWN VR_OUT...\n");
        return 2;
    }
    fh_fmu F;
    if (fh_load(&F, atoi(argv[1]), argv[2], argv[3], argv[4])) return 2;
    const double seconds = atof(argv[5]), h = atof(argv[6]);
    const unsigned vr_c = (unsigned)atoi(argv[7]), vr_t = (unsigned)atoi(argv[8]), vr_w = (unsigned)atoi(argv[9]);
    const int nout = argc - 10;
    unsigned *vr = malloc(sizeof(unsigned) * (size_t)nout);
    double *y = malloc(sizeof(double) * (size_t)nout);
    const long n = (long)(seconds / h + 0.5);
    double *wall = malloc(sizeof(double) * (size_t)n), *cpu = malloc(sizeof(double) * (size_t)n);
    const long every = (long)(10.0 / h + 0.5), n_mem = n / every + 2;
    long *mem = malloc(sizeof(long) * (size_t)n_mem), m = 0;
    if (!vr || !y || !wall || !cpu || !mem) return 2;
    for (int j = 0; j < nout; j++) vr[j] = (unsigned)atoi(argv[10 + j]);
    /* the host's own arrays touched now: their pages would otherwise become resident during the
     * run (16 bytes a step) and look like the FMU's growth */
    memset(wall, 0, sizeof(double) * (size_t)n);
    memset(cpu, 0, sizeof(double) * (size_t)n);
    memset(mem, 0, sizeof(long) * (size_t)n_mem);
    void *c = fh_instantiate(&F, "hour", NULL);
    double c0 = 0, t0 = 0;
    if (!c || fh_init(&F, c) || fh_get(&F, c, vr_c, &c0) || fh_get(&F, c, vr_t, &t0)) {
        fprintf(stderr, "start failed: %s\n", fh_last_message);
        return 1;
    }
    const double pi = 3.14159265358979323846;
    mem[m++] = rss_kb();
    double start = now(CLOCK_MONOTONIC), start_cpu = now(CLOCK_THREAD_CPUTIME_ID);
    for (long k = 0; k < n; k++) {
        const double t = k * h;
        double w0 = now(CLOCK_MONOTONIC), u0 = now(CLOCK_THREAD_CPUTIME_ID);
        int rc = fh_set(&F, c, vr_c, c0 + 0.01 * sin(2 * pi * 0.5 * t)) ||
                 fh_set(&F, c, vr_t, t0 * (1.0 + 0.05 * sin(2 * pi * 0.2 * t))) ||
                 fh_set(&F, c, vr_w, 0.2 * sin(2 * pi * 0.1 * t)) || fh_step(&F, c, t, h);
        for (int j = 0; j < nout && !rc; j++) rc = fh_get(&F, c, vr[j], &y[j]);
        wall[k] = now(CLOCK_MONOTONIC) - w0;
        cpu[k] = now(CLOCK_THREAD_CPUTIME_ID) - u0;
        if (rc) {
            fprintf(stderr, "step %ld (t = %g s) failed: %s\n", k, t, fh_last_message);
            return 1;
        }
        if ((k + 1) % every == 0 && m < n_mem) mem[m++] = rss_kb();
    }
    double total = now(CLOCK_MONOTONIC) - start, total_cpu = now(CLOCK_THREAD_CPUTIME_ID) - start_cpu;
    /* the ten slowest steps by wall time and by CPU time, with the other (wall >> CPU: the
     * thread was not running; CPU high: work) */
    for (int by = 0; by < 2; by++) {
        const double *key = by ? cpu : wall;
        long top[10];
        int ntop = 0;
        for (long k = 0; k < n; k++) {
            int pos = ntop;
            while (pos > 0 && key[k] > key[top[pos - 1]]) pos--;
            if (pos >= 10) continue;
            if (ntop < 10) ntop++;
            for (int q = ntop - 1; q > pos; q--) top[q] = top[q - 1];
            top[pos] = k;
        }
        printf(by ? "\"slowest_cpu\": [" : "{\"slowest_wall\": [");
        for (int q = 0; q < ntop; q++)
            printf("%s{\"step\": %ld, \"t_s\": %.2f, \"wall_ms\": %.4f, \"cpu_ms\": %.4f}", q ? ", " : "", top[q],
                   top[q] * h, 1e3 * wall[top[q]], 1e3 * cpu[top[q]]);
        printf("], ");
    }
    printf("\"steps\": %ld, \"step_s\": %g, \"simulated_s\": %g, \"wall_s\": %.3f, \"cpu_s\": %.3f, "
           "\"real_time_factor\": %.1f, ", n, h, n * h, total, total_cpu, n * h / total);
    long over = 0, over_cpu = 0; /* steps that took longer than the simulated time they advance */
    for (long k = 0; k < n; k++) over += wall[k] > h, over_cpu += cpu[k] > h;
    printf("\"steps_over_real_time\": %ld, \"steps_over_real_time_cpu\": %ld, ", over, over_cpu);
    qsort(wall, (size_t)n, sizeof *wall, cmp);
    qsort(cpu, (size_t)n, sizeof *cpu, cmp);
    printf("\"wall_ms\": {\"p50\": %.4f, \"p99\": %.4f, \"p99.9\": %.4f, \"p99.99\": %.4f, \"max\": %.4f}, ",
           1e3 * quantile(wall, n, 0.5), 1e3 * quantile(wall, n, 0.99), 1e3 * quantile(wall, n, 0.999),
           1e3 * quantile(wall, n, 0.9999), 1e3 * wall[n - 1]);
    printf("\"cpu_ms\": {\"p50\": %.4f, \"p99\": %.4f, \"p99.9\": %.4f, \"p99.99\": %.4f, \"max\": %.4f}, ",
           1e3 * quantile(cpu, n, 0.5), 1e3 * quantile(cpu, n, 0.99), 1e3 * quantile(cpu, n, 0.999),
           1e3 * quantile(cpu, n, 0.9999), 1e3 * cpu[n - 1]);
    printf("\"rss_kb\": [");
    for (long q = 0; q < m; q++) printf("%s%ld", q ? ", " : "", mem[q]);
    printf("]}\n");
    fh_free(&F, c);
    free(vr); free(y); free(wall); free(cpu); free(mem);
    return 0;
}
