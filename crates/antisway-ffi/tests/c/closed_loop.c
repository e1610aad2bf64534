/*
 * A C program on antisway.h: builds the controller whose TOML file is argv[1] (robot file
 * argv[2] and fuzzy .fis/.fll file argv[3], "-" for none) for a 1 kHz loop, steps it through
 * a fixed measurement sequence and prints, per step, the command's bits and fault, and the
 * gains in use. The sequence uses + − × ÷ on exact inputs only (no libm), so a Rust program
 * can make the very same measurements (tests/c_api.rs compares the two outputs).
 *
 *   cc -std=c99 -O2 -ffp-contract=off -I include tests/c/closed_loop.c libantisway_ffi.a -lm -lpthread -ldl
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "antisway.h"

static char *slurp(const char *path) {
    if (strcmp(path, "-") == 0) return NULL;
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); exit(2); }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (fread(s, 1, (size_t)n, f) != (size_t)n) { perror(path); exit(2); }
    s[n] = 0;
    fclose(f);
    return s;
}

static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

/* The k-th measurement: a triangle-wave offset with a step, its difference rate, a slow
 * forearm ramp and a planned rear arm; NaN at step 1500 (antisway_ffi::reference_measurement
 * makes the same numbers by the same operations). */
static antisway_measurement measurement(int k) {
    const double dt = 0.001;
    int phase = k % 800;
    double tri = phase < 400 ? (double)phase / 400.0 : (double)(800 - phase) / 400.0;
    double offset = 0.0004 * (tri - 0.5) + (k >= 2000 ? 0.0002 : 0.0);
    double rate = (phase < 400 ? 0.0004 : -0.0004) / 0.4;
    antisway_measurement m;
    m.time = (double)k * dt;
    m.dt = dt;
    m.body_offset = k == 1500 ? NAN : offset;
    m.body_offset_rate = rate;
    m.forearm_pitch = 0.0001 * (double)(k % 1000);
    m.has_rear_pitch = 1;
    m.rear_pitch = 0.00005 * (double)k;
    m.rear_rate = 0.05;
    return m;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s CONTROLLER.toml ROBOT.toml|- FUZZY.fis|-\n", argv[0]);
        return 2;
    }
    char *controller = slurp(argv[1]);
    char *robot = slurp(argv[2]);
    char *fuzzy = slurp(argv[3]);
    antisway_limits limits = {1.0, -1.0471975511965976, 1.0471975511965976};
    char error[512];
    antisway_controller *c =
        antisway_controller_new(controller, robot, fuzzy, 0.001, limits, error, sizeof error);
    if (!c) {
        printf("error: %s\n", error);
        return 1;
    }
    printf("version %s\n", antisway_version());
    for (int k = 0; k < 4000; k++) {
        if (k == 3000) antisway_controller_reset(c);
        antisway_measurement m = measurement(k);
        antisway_command cmd;
        if (antisway_controller_step(c, &m, &cmd) != 0) return 3;
        double kp, ki, kd;
        if (antisway_controller_gains(c, &kp, &ki, &kd))
            printf("%d %016" PRIx64 " %d %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", k,
                   bits(cmd.forearm_speed), (int)cmd.fault, bits(kp), bits(ki), bits(kd));
        else
            printf("%d %016" PRIx64 " %d\n", k, bits(cmd.forearm_speed), (int)cmd.fault);
    }
    if (antisway_controller_step(NULL, NULL, NULL) != -1) return 4;
    antisway_controller_free(c);
    antisway_controller_free(NULL);
    free(controller);
    free(robot);
    free(fuzzy);
    return 0;
}
