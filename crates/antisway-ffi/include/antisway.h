/*
 * antisway.h: the anti-swing controllers of antisway, for control-board firmware in C.
 *
 * The functions are those of the Rust crate antisway-ffi (link its static library,
 * libantisway_ffi.a). A controller is described by the same TOML text as the files in
 * antisway's controllers/ directory (or the one `antisway optimize` writes), so the board
 * runs exactly the controller that was simulated and swept: the same code, the same bits.
 *
 * Units are SI throughout: m, m/s, rad, rad/s, s.
 *
 * Typical use, once per control period of `period` seconds:
 *
 *     char err[256];
 *     antisway_limits lim = { 1.0, -1.0471975511965976, 1.0471975511965976 };
 *     antisway_controller *c = antisway_controller_new(toml_text, NULL, NULL, 0.001, lim,
 *                                                      err, sizeof err);
 *     if (!c) { report(err); }
 *     ...
 *     antisway_measurement m = { t, 0.001, offset, offset_rate, pitch, 0, 0.0, 0.0 };
 *     antisway_command cmd;
 *     antisway_controller_step(c, &m, &cmd);   // cmd.forearm_speed → the pitch servo
 *     ...
 *     antisway_controller_free(c);
 *
 * Bare-metal builds (the crate's `c-runtime` feature, no std) take their memory from the
 * firmware's malloc/calloc/free (a controller allocates only when it is built) and call
 * antisway_panic on a bug in the library, which the firmware must define: it should stop
 * the pitch joint and reset the board. It must not return.
 */
#ifndef ANTISWAY_H
#define ANTISWAY_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* What a controller sees at one sample (Rust: antisway_control::Measurement). */
typedef struct antisway_measurement {
    double time;             /* s since the controller was started */
    double dt;               /* s since the previous sample (> 0) */
    double body_offset;      /* δ (m) */
    double body_offset_rate; /* dδ/dt (m/s), as the sensing chain estimates it */
    double forearm_pitch;    /* measured θ1 (rad) */
    int32_t has_rear_pitch;  /* 1: the two fields below hold the planned θ5 and its rate */
    double rear_pitch;       /* planned θ5 (rad) */
    double rear_rate;        /* planned dθ5/dt (rad/s) */
} antisway_measurement;

/* Why a command is not the controller's normal law (Rust: antisway_control::Fault). */
enum {
    ANTISWAY_FAULT_NONE = 0,
    /* command set to 0, state untouched: a NaN or infinite value, |body_offset| > 200 m,
       |body_offset_rate| > 1e4 m/s, or dt outside 1e-9 ... 1000 s */
    ANTISWAY_FAULT_INVALID_MEASUREMENT = 1,
    /* the same code under its name before the bounds were added (kept for old firmware) */
    ANTISWAY_FAULT_NON_FINITE_MEASUREMENT = ANTISWAY_FAULT_INVALID_MEASUREMENT,
    /* command set to 0; a PID law's state starts over, as after antisway_controller_reset */
    ANTISWAY_FAULT_NON_FINITE_OUTPUT = 2,
    ANTISWAY_FAULT_MISSING_PLAN = 3            /* feedback part only */
};

/* What the controller asks of the forearm pitch joint. */
typedef struct antisway_command {
    double forearm_speed; /* ω (rad/s), within the limits, never NaN */
    int32_t fault;        /* ANTISWAY_FAULT_* */
} antisway_command;

/* The pitch joint's limits the controller honours (max_speed > 0, min_angle < max_angle). */
typedef struct antisway_limits {
    double max_speed; /* rad/s */
    double min_angle; /* rad */
    double max_angle; /* rad */
} antisway_limits;

typedef struct antisway_controller antisway_controller;

/*
 * Builds the controller `controller_toml` describes (NUL-terminated UTF-8, the format of
 * antisway's controllers/ files) for a loop of `sample_period` seconds (1e-9 to 1000).
 *   robot_toml:      a robot file's text (robots/paper.toml's format), or NULL for the
 *                    paper's robot; the feedforward's inverse statics and ADRC's b0 use it.
 *   fuzzy_text:      the text of the .fis or .fll file a fuzzy controller's `fuzzy.file`
 *                    names (the board has no files), or NULL for its built-in `fuzzy.rules`.
 *   error/error_len: on failure, a NUL-terminated message naming the field and the fix
 *                    (truncated to error_len − 1 bytes); may be NULL.
 * Returns NULL on failure. Free the controller with antisway_controller_free, once: using it
 * after that, or freeing it twice, is undefined behaviour.
 */
antisway_controller *antisway_controller_new(const char *controller_toml,
                                             const char *robot_toml,
                                             const char *fuzzy_text,
                                             double sample_period,
                                             antisway_limits limits,
                                             char *error,
                                             size_t error_len);

/* One control step. Returns 0, or −1 if a pointer is NULL (then nothing is written). */
int32_t antisway_controller_step(antisway_controller *controller,
                                 const antisway_measurement *measurement,
                                 antisway_command *command);

/* Back to the initial state (integrators, filters, observers); NULL is ignored. */
void antisway_controller_reset(antisway_controller *controller);

/*
 * The PID gains the controller used at its last step (a fuzzy PID's scheduled ones), for
 * telemetry: returns 1 and writes them, or 0 for a law without PID gains or a NULL
 * controller (a NULL kp, ki or kd is not written).
 */
int32_t antisway_controller_gains(const antisway_controller *controller,
                                  double *kp, double *ki, double *kd);

/* Frees a controller (NULL is ignored). */
void antisway_controller_free(antisway_controller *controller);

/* The library's version, e.g. "0.1.0" (a static string). */
const char *antisway_version(void);

/*
 * The board's side of the host <-> board link (docs/protocol.md): the frames a board exchanges
 * with `antisway hil`, by the host's own codec (postcard, CRC-32, COBS). An encoded frame ends
 * with its 0 delimiter; bytes read from the line up to a 0 are one frame to decode (with or
 * without that 0; a 0 before the end is refused as BAD_COBS: hand decode one frame at a time,
 * or the frames after the first would be lost). No bytes before the 0 is idle fill: EMPTY,
 * to be skipped, not counted as damage. The encode functions return the bytes written, the
 * others 0; all return a negative ANTISWAY_LINK_* error on failure (antisway_link_error names
 * it).
 */
enum {
    ANTISWAY_LINK_BUFFER_TOO_SMALL = -1,
    ANTISWAY_LINK_BAD_ARGUMENT = -2,
    ANTISWAY_LINK_OVERSIZE = -3,
    ANTISWAY_LINK_BAD_COBS = -4,
    ANTISWAY_LINK_BAD_CRC = -5,
    ANTISWAY_LINK_WRONG_VERSION = -6,
    ANTISWAY_LINK_MALFORMED = -7,
    ANTISWAY_LINK_EMPTY = -8
};

/* Message kinds of antisway_link_message.kind. */
enum {
    ANTISWAY_LINK_HELLO = 1,
    ANTISWAY_LINK_TELEMETRY = 2,
    ANTISWAY_LINK_COMMAND = 3,
    ANTISWAY_LINK_HEARTBEAT = 4,
    ANTISWAY_LINK_FAULT_REPORT = 5,
    /* Processor in the loop (`antisway pil`, docs/protocol.md): the host sends the board's
     * controller a measurement, the board answers with the controller's command. */
    ANTISWAY_LINK_CONTROLLER_INPUT = 6,
    ANTISWAY_LINK_CONTROLLER_OUTPUT = 7
};

/* Board -> host at the board's telemetry rate (Rust: antisway_link::Telemetry). */
typedef struct antisway_telemetry {
    uint64_t board_time_us;    /* the board's clock when the sensors were read */
    float swing_angle;         /* β from the angle sensor (rad) */
    float forearm_pitch;       /* θ1 from its encoder (rad) */
    float rear_pitch;          /* θ5 from its encoder (rad) */
    uint16_t status;           /* status bits (docs/protocol.md) */
    uint32_t last_command_seq; /* the last command accepted (0: none yet) */
} antisway_telemetry;

/* One decoded frame: `kind` says which fields hold it. */
typedef struct antisway_link_message {
    int32_t kind;
    uint32_t seq;
    uint8_t hello_version;
    int32_t hello_role;             /* 0 host, 1 board */
    float command_speed;            /* ω (rad/s) */
    int32_t command_mode;           /* 0 run, 1 hold, 2 safe-stop */
    uint32_t command_telemetry_seq; /* the telemetry frame it answers */
    uint64_t telemetry_board_time_us;
    float telemetry_swing_angle;
    float telemetry_forearm_pitch;
    float telemetry_rear_pitch;
    uint16_t telemetry_status;
    uint32_t telemetry_last_command_seq;
    uint64_t heartbeat_time_us;
    int32_t fault_code;             /* 0 version, 1 watchdog, 2 command out of range, 3 safety */
    uint32_t fault_detail;
    antisway_measurement input;     /* controller input: step the controller with it */
    double output_speed;            /* controller output: ω (rad/s) */
    int32_t output_fault;           /* its ANTISWAY_FAULT_* */
    uint32_t output_input_seq;      /* the input it answers */
} antisway_link_message;

/* The longest encoded frame (bytes, its 0 included): a buffer this long takes any frame. */
size_t antisway_link_max_frame(void);

int32_t antisway_link_encode_hello(uint32_t seq, uint8_t *out, size_t out_len);
int32_t antisway_link_encode_telemetry(uint32_t seq, const antisway_telemetry *telemetry,
                                       uint8_t *out, size_t out_len);
int32_t antisway_link_encode_heartbeat(uint32_t seq, uint64_t time_us, uint8_t *out,
                                       size_t out_len);
int32_t antisway_link_encode_fault(uint32_t seq, int32_t code, uint32_t detail, uint8_t *out,
                                   size_t out_len);
/* The board's answer to a controller input (seq of that frame): its command's speed and fault. */
int32_t antisway_link_encode_controller_output(uint32_t seq, const antisway_command *command,
                                               uint32_t input_seq, uint8_t *out, size_t out_len);
int32_t antisway_link_decode(const uint8_t *frame, size_t len, antisway_link_message *out);
const char *antisway_link_error(int32_t code);

#ifdef __cplusplus
}
#endif

#endif /* ANTISWAY_H */
