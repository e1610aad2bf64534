/*
 * The link functions of antisway.h from C: encodes a hello, three telemetry frames, a heartbeat,
 * a fault report and a controller output, printing each frame as hex; then decodes the frames given as hex
 * arguments (one per argument), printing their fields. tests/c_api.rs checks both against the
 * Rust codec that `antisway hil` runs.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "antisway.h"

static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

static void print_frame(const char *what, const uint8_t *b, int32_t n) {
    if (n < 0) {
        printf("%s error %d %s\n", what, (int)n, antisway_link_error(n));
        return;
    }
    printf("%s ", what);
    for (int32_t i = 0; i < n; i++) printf("%02x", b[i]);
    printf("\n");
}

int main(int argc, char **argv) {
    uint8_t buf[256];
    if (antisway_link_max_frame() > sizeof buf) return 2;
    print_frame("hello", buf, antisway_link_encode_hello(1, buf, sizeof buf));
    for (uint32_t k = 0; k < 3; k++) {
        antisway_telemetry t = {1000u * k, 0.001f * (float)k, -0.25f, 0.19f, (uint16_t)(1u << k),
                                k};
        print_frame("telemetry", buf, antisway_link_encode_telemetry(2 + k, &t, buf, sizeof buf));
    }
    print_frame("heartbeat", buf, antisway_link_encode_heartbeat(5, 123456789ull, buf, sizeof buf));
    print_frame("fault", buf, antisway_link_encode_fault(6, 1, 42, buf, sizeof buf));
    print_frame("small", buf, antisway_link_encode_hello(7, buf, 4));
    print_frame("badcode", buf, antisway_link_encode_fault(8, 9, 0, buf, sizeof buf));
    /* Processor in the loop: the board's answer to input 42, then one with no such fault. */
    antisway_command answer = {0.125, 1};
    print_frame("output", buf, antisway_link_encode_controller_output(9, &answer, 42, buf, sizeof buf));
    answer.fault = 9;
    print_frame("badfault", buf,
                antisway_link_encode_controller_output(10, &answer, 42, buf, sizeof buf));
    for (int i = 1; i < argc; i++) {
        size_t n = strlen(argv[i]) / 2;
        for (size_t j = 0; j < n && j < sizeof buf; j++) {
            unsigned v;
            sscanf(argv[i] + 2 * j, "%2x", &v);
            buf[j] = (uint8_t)v;
        }
        antisway_link_message m;
        int32_t rc = antisway_link_decode(buf, n, &m);
        if (rc != 0) {
            printf("decoded error %d %s\n", (int)rc, antisway_link_error(rc));
            continue;
        }
        if (m.kind == ANTISWAY_LINK_CONTROLLER_INPUT) {
            const antisway_measurement *x = &m.input;
            printf("decoded kind %d seq %" PRIu32 " input %016" PRIx64 " %016" PRIx64 " %016" PRIx64
                   " %016" PRIx64 " %016" PRIx64 " %d %016" PRIx64 " %016" PRIx64 "\n",
                   (int)m.kind, m.seq, bits(x->time), bits(x->dt), bits(x->body_offset),
                   bits(x->body_offset_rate), bits(x->forearm_pitch), (int)x->has_rear_pitch,
                   bits(x->rear_pitch), bits(x->rear_rate));
            continue;
        }
        printf("decoded kind %d seq %" PRIu32 " speed %.9g mode %d answers %" PRIu32 "\n",
               (int)m.kind, m.seq, (double)m.command_speed, (int)m.command_mode,
               m.command_telemetry_seq);
    }
    return 0;
}
