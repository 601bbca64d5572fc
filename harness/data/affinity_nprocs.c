/*
 * get_nprocs() as the number of CPUs this process may run on (its affinity mask), preloaded
 * into the libcosim engine child of harness/system/cosim.py when the process is pinned to
 * fewer CPUs than the machine has.
 *
 * Why: libcosim sizes the thread pool of its fixed-step algorithm by
 * std::thread::hardware_concurrency(), which libstdc++ takes from glibc's get_nprocs(): the
 * CPUs online, whatever the affinity. Pinned to one core, libcosim 0.0.6 then steps every
 * FMU on a worker thread that shares the core with the waiting main thread, two context
 * switches per step for nothing (README, "Speed"). The count returned here is what the
 * process can use; nothing else of the run changes (the FMUs of one step are independent).
 */
#define _GNU_SOURCE
#include <sched.h>
#include <unistd.h>

int get_nprocs(void)
{
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) {
        return CPU_COUNT(&set);
    }
    return (int)sysconf(_SC_NPROCESSORS_ONLN); /* glibc's own count, not this function */
}
