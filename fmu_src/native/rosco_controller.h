/*
 * ROSCO's DISCON controller as the Rotor5MW model uses it (rosco_controller.c).
 */
#ifndef FLOATDAMP_ROSCO_CONTROLLER_H
#define FLOATDAMP_ROSCO_CONTROLLER_H

#include <stddef.h>
#include <stdio.h>

#include "frame.h"

#define N_SWAP 2048 /* >= 1018: Ext_Interface = 1 reads platform records 1001-1018 */
#define MSG_SIZE 1024
#define PATH_LEN 4096

typedef void DisconFunction(float *swap, int *fail, const char *infile, const char *outname,
                            char *msg);

/* One private instance of ROSCO's DISCON (DisconController in rotor.py). */
typedef struct {
    void *handle; /* the Library of rosco_controller.c */
    DisconFunction *discon;
    float swap[N_SWAP];
    int fail;
    char msg[MSG_SIZE];
    char dir[PATH_LEN]; /* the temporary folder of the inputs, "" once removed */
    char infile[PATH_LEN];
    char outname[PATH_LEN];
    char copy[PATH_LEN]; /* the library's private copy while it must stay on disk, or "" */
    char capture[PATH_LEN]; /* the file of `out` (Windows), or "" */
    FILE *out;          /* ROSCO's standard output lands here when descriptor 1 is redirected */
    char *text;         /* or here, from the runtime's write (rosco_controller.c), NUL-ended */
    size_t text_len, text_cap;
    int text_dropped;   /* 1 if `text` could not take all of one FMI call's output */
    int captured;       /* 1 during the DISCON calls of one FMI call */
    int redirected;     /* 1 while descriptor 1 is sent to `out` for them */
    int hooked;         /* 1 if ROSCO's runtime writes descriptor 1 into `text` (Linux) */
    int saved_stdout;   /* the host's standard output meanwhile, or -1 */
    int lock_fd;        /* the process-wide lock of the redirection (Linux), or -1 */
    long calls;
    int finished;
} Discon;

/* A private controller for the parameters val (rotor_model.h's table): its library copy
 * loaded, its DISCON.IN written; NULL with the reason in why. */
Discon *discon_open(const Frame *f, const double *val, char *why, size_t len);
/* One DISCON call on c->swap, with standard output captured until capture_end. */
void discon_call(Discon *c);
/* The host's standard output back, and what ROSCO wrote logged (nothing may be logged while
 * captured). */
void capture_end(Frame *f, Discon *c);
/* 1 if ROSCO's inputs (DISCON.IN and the performance file) are on disk for its first call:
 * ROSCO stops the whole process (a Fortran runtime error) when it cannot open them. */
int discon_inputs_present(const Discon *c);
/* ROSCO's inputs removed once read; at the end (last) the folder with what must stay on disk
 * while the library is loaded. */
void remove_inputs(Discon *c, int last);
/* The last DISCON call, then the library and every file gone. */
void discon_close(Frame *f, Discon *c);

#endif
