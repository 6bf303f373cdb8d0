/*
 * lattice.c -- plain C baseline of the granular-pile cellular automaton
 * (Cizeau, Makse & Stanley 1999, lattice model), as pinned down in
 * docs/model.md section 1.
 *
 * This is the "plain C baseline" that docs/performance.md compares the Rust
 * implementation against. It is NOT part of the Cargo build or of the tests;
 * benches/plain_c/run.sh builds and times it on its own.
 *
 * It is deliberately the straightforward program a careful C programmer would
 * write first: every step loops over all columns, the neighbour heights are
 * copied at the start of every step, packets are advected with a plain copy
 * loop, and the pile is a full 2D byte array with one byte per cell.
 * Build with:  gcc -O2 -o lattice lattice.c
 *
 * Usage:   lattice L max_height out.npy
 *
 * Fixed parameters (the paper's Fig. 3a): N1 = N2 = 10, s11 = 4, s12 = 7,
 * s21 = 2, s22 = 5, epsilon = 1, thick flow, 1 substrate grain per column,
 * wall to the right of column L.
 *
 * Output: the pile as NumPy .npy (uint8, shape [H, L], H = max column height,
 * row 0 the bottom, codes 0 empty, 1 small, 2 large, 3 substrate), and one line
 *   steps=<n> static_small=<n> static_large=<n> rolling_small=<n> rolling_large=<n>
 */

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Cell codes of the pile. */
#define EMPTY     0
#define SMALL     1
#define LARGE     2
#define SUBSTRATE 3

/* Fig. 3a parameters. */
#define N1        10  /* small grains poured per step */
#define N2        10  /* large grains poured per step */
#define S11       4   /* repose slope: rolling small on small */
#define S12       7   /* rolling small on large */
#define S21       2   /* rolling large on small */
#define S22       5   /* rolling large on large */
#define EPSILON   1   /* thick flow: large interacts only if r1 < EPSILON */
#define N_SUBSTR  1   /* substrate grains per column at the start */

/* Extra rows above max_height so that no column can run off the array. */
#define MARGIN    (2 * (N1 + N2) + 16)

static void die(const char *msg)
{
    fprintf(stderr, "lattice: %s\n", msg);
    exit(1);
}

/* Parse a positive integer command-line argument. */
static long parse_positive(const char *s, const char *what)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v <= 0) {
        fprintf(stderr, "lattice: %s must be a positive integer, got '%s'\n",
                what, s);
        exit(2);
    }
    return v;
}

/* The pile: rows * L bytes, cell (row k, column i) at pile[k * L + i]
 * (0-based column i), row 0 the bottom. Row-major in this order, the first H
 * rows are exactly the .npy array of shape [H, L]. */
static uint8_t *pile;
static long L;
static long rows;

/* Surface species of column i with height h: the top grain, substrate and the
 * bare floor count as large. */
static int surface(long i, long h)
{
    if (h == 0)
        return LARGE;
    int top = pile[(h - 1) * L + i];
    return top == SMALL ? SMALL : LARGE;
}

/* Stack one grain of species sp on column i; h[i] grows by one. */
static void stack(long *h, long i, int sp)
{
    if (h[i] >= rows)
        die("pile array too small (column exceeded max_height + margin)");
    pile[h[i] * L + i] = (uint8_t)sp;
    h[i] += 1;
}

/* Write the first H rows of the pile as a NumPy .npy file, format 1.0. */
static void write_npy(const char *path, long H)
{
    char header[256];
    int n = snprintf(header, sizeof header,
                     "{'descr': '|u1', 'fortran_order': False, 'shape': (%ld, %ld), }",
                     H, L);
    /* Pad with spaces so that 10-byte preamble + header is a multiple of 64,
     * the last byte of the header being '\n'. */
    int total = 10 + n + 1;
    int pad = (64 - total % 64) % 64;
    if (n + pad + 1 >= (int)sizeof header)
        die("npy header too long");
    memset(header + n, ' ', (size_t)pad);
    header[n + pad] = '\n';
    int hlen = n + pad + 1;

    FILE *f = fopen(path, "wb");
    if (!f) {
        perror(path);
        exit(1);
    }
    unsigned char pre[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0,
                             (unsigned char)(hlen & 0xff),
                             (unsigned char)(hlen >> 8)};
    if (fwrite(pre, 1, 10, f) != 10 ||
        fwrite(header, 1, (size_t)hlen, f) != (size_t)hlen ||
        fwrite(pile, 1, (size_t)(H * L), f) != (size_t)(H * L))
        die("write error");
    if (fclose(f) != 0)
        die("write error");
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s L max_height out.npy\n", argv[0]);
        return 2;
    }
    L = parse_positive(argv[1], "L");
    long max_height = parse_positive(argv[2], "max_height");
    const char *out_path = argv[3];

    rows = max_height + MARGIN;
    if (rows < N_SUBSTR + 1)
        rows = N_SUBSTR + 1;

    /* State. Columns are 0-based here: column i of docs/model.md is index i-1. */
    pile = calloc((size_t)rows * (size_t)L, 1);
    long *h = calloc((size_t)L, sizeof *h);      /* static heights */
    long *h_old = calloc((size_t)L, sizeof *h_old); /* heights at step start */
    long *r1 = calloc((size_t)L, sizeof *r1);    /* rolling small per column */
    long *r2 = calloc((size_t)L, sizeof *r2);    /* rolling large per column */
    if (!pile || !h || !h_old || !r1 || !r2)
        die("out of memory");

    /* Initial substrate. */
    for (long i = 0; i < L; i++)
        for (int k = 0; k < N_SUBSTR; k++)
            stack(h, i, SUBSTRATE);

    long steps = 0;
    while (h[0] < max_height) {   /* stop check, before the pour */
        /* 1. Pour at column 1. */
        r1[0] += N1;
        r2[0] += N2;

        /* 2. Capture. All columns act at once: use the heights at the start
         * of the step for the downstream neighbour. */
        memcpy(h_old, h, (size_t)L * sizeof *h);

        for (long i = 0; i < L - 1; i++) {
            /* Thick flow: the large grain may interact only if the packet
             * held fewer than EPSILON small grains before (a). */
            int large_may_act = r1[i] < EPSILON;

            /* (a) one small grain interacts. */
            if (r1[i] >= 1) {
                int b = surface(i, h[i]);
                long s = (b == SMALL) ? S11 : S12;
                if (h[i] - h_old[i + 1] <= s) {
                    stack(h, i, SMALL);
                    r1[i] -= 1;
                }
            }

            /* (b) one large grain interacts, seeing h and b as left by (a). */
            if (r2[i] >= 1 && large_may_act) {
                int b = surface(i, h[i]);
                long s = (b == SMALL) ? S21 : S22;
                if (h[i] - h_old[i + 1] <= s) {
                    stack(h, i, LARGE);
                    r2[i] -= 1;
                }
            }
        }

        /* Wall column L: the whole packet is captured, small grains first,
         * then large grains. */
        {
            long i = L - 1;
            while (r1[i] > 0) {
                stack(h, i, SMALL);
                r1[i] -= 1;
            }
            while (r2[i] > 0) {
                stack(h, i, LARGE);
                r2[i] -= 1;
            }
        }

        /* 3. Advect: every packet moves one column to the right. Column L's
         * packet is empty now (all captured), so nothing is lost. */
        for (long i = L - 1; i > 0; i--) {
            r1[i] = r1[i - 1];
            r2[i] = r2[i - 1];
        }
        r1[0] = 0;
        r2[0] = 0;

        steps++;
    }

    /* Counts. */
    long H = 0;
    for (long i = 0; i < L; i++)
        if (h[i] > H)
            H = h[i];

    long static_small = 0, static_large = 0;
    for (long k = 0; k < H * L; k++) {
        if (pile[k] == SMALL)
            static_small++;
        else if (pile[k] == LARGE)
            static_large++;
    }
    long rolling_small = 0, rolling_large = 0;
    for (long i = 0; i < L; i++) {
        rolling_small += r1[i];
        rolling_large += r2[i];
    }

    /* Conservation check: poured = static + rolling (a wall: no outflow). */
    if (static_small + rolling_small != steps * N1 ||
        static_large + rolling_large != steps * N2)
        die("grain conservation violated");

    write_npy(out_path, H);

    printf("steps=%ld static_small=%ld static_large=%ld "
           "rolling_small=%ld rolling_large=%ld\n",
           steps, static_small, static_large, rolling_small, rolling_large);

    free(pile);
    free(h);
    free(h_old);
    free(r1);
    free(r2);
    return 0;
}
