/*
 * The stepping loop of the libcosim engine child (harness/system/cosim.py): k steps of a
 * libcosim execution, the signals read after each step from a last-value observer into one
 * row of the output.
 *
 * Why in C: libcosim's time-series observer keeps every sample in a std::map per variable
 * (a node allocated, the tree rebalanced and the oldest node erased per signal and step)
 * and copies its map of time points on every read; with the 20 signals of a system that
 * was 0.6 to 1.5 s of an hour of 0.025 s steps. A last-value observer keeps one value per
 * variable, but reading it from Python after every step would cost more than that.
 *
 * libcosimc's functions come in as pointers, the ones libcosimpy loaded, so this links
 * against nothing and there is one libcosim in the process.
 */
#include <stddef.h>
#include <stdint.h>

/* cosim_execution_step(execution, steps): 0 on success */
typedef int (*StepFunction)(void *execution, size_t steps);
/* cosim_observer_slave_get_real(observer, slave, references, n, values): 0 on success */
typedef int (*GetRealFunction)(void *observer, int slave, const uint32_t *references, size_t n,
                               double *values);

/* k steps; after step i, the n_refs[g] references of slave[g] (refs, group after group) into
 * out[i * width + ...] in that order. Returns k, or the number of steps done before the one
 * that failed, or -(1 + i) when reading the values after step i failed. */
long fd_cosim_record(void *execution, void *observer, StepFunction step,
                     GetRealFunction get_real, int n_groups, const int *slave,
                     const int *n_refs, const uint32_t *refs, int width, long k, double *out)
{
    long i;
    for (i = 0; i < k; i++) {
        double *row = out + (size_t)i * (size_t)width;
        int g, at = 0;
        if (step(execution, 1) != 0) {
            return i;
        }
        for (g = 0; g < n_groups; g++) {
            if (get_real(observer, slave[g], refs + at, (size_t)n_refs[g], row + at) != 0) {
                return -1 - i;
            }
            at += n_refs[g];
        }
    }
    return k;
}
