/*
 * Processor in the loop, the board's side in C
 * (`antisway pil --qemu --firmware target/board-c-m4/pil.elf`): the controller of antisway.h
 * steps on the board, the host simulates the robot and sends each
 * control instant's measurement over UART0; the board answers with the controller's command.
 * The same exchange as firmware/board-m4/src/bin/pil.rs (docs/protocol.md, "Processor in the
 * loop"), with the same arguments: LABEL|DIR PERIOD MAX_SPEED MIN_ANGLE MAX_ANGLE — DIR a
 * directory with controller.toml, robot.toml and fuzzy.fis|fll (what `antisway pil --qemu`
 * writes), or LABEL a file of controllers/ for the paper's robot (all read through
 * semihosting). Built by
 * firmware/c-m4/run.sh --build (the ELF's path is printed).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "antisway.h"

/* The CMSDK APB UART0 of the MPS2 boards, and the NVIC's UART0-receive line (IRQ 0). */
#define UART_DATA (*(volatile uint32_t *)0x40004000u)
#define UART_STATE (*(volatile uint32_t *)0x40004004u)
#define UART_CTRL (*(volatile uint32_t *)0x40004008u)
#define UART_INTCLEAR (*(volatile uint32_t *)0x4000400Cu)
#define UART_BAUDDIV (*(volatile uint32_t *)0x40004010u)
#define NVIC_ISER0 (*(volatile uint32_t *)0xE000E100u)
#define NVIC_ICPR0 (*(volatile uint32_t *)0xE000E280u)
#define TX_FULL 1u
#define RX_FULL 2u

/* Receive interrupt on but masked (PRIMASK): it only wakes the core from wfi. */
static void uart_init(void) {
    __asm volatile("cpsid i");
    UART_BAUDDIV = 16;
    UART_CTRL = 1u | 2u | 8u; /* transmit, receive, receive interrupt */
    NVIC_ISER0 = 1u;
}

static uint8_t uart_read(void) {
    while (!(UART_STATE & RX_FULL)) __asm volatile("wfi");
    uint8_t b = (uint8_t)UART_DATA;
    UART_INTCLEAR = RX_FULL;
    NVIC_ICPR0 = 1u;
    return b;
}

static void uart_write(const uint8_t *b, int32_t n) {
    for (int32_t i = 0; i < n; i++) {
        while (UART_STATE & TX_FULL) {
        }
        UART_DATA = b[i];
    }
}

static char *slurp(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (!s || fread(s, 1, (size_t)n, f) != (size_t)n) exit(2);
    s[n] = 0;
    fclose(f);
    return s;
}

int main(int argc, char **argv) {
    if (argc != 6) {
        printf("pil: usage: pil LABEL|DIR PERIOD MAX_SPEED MIN_ANGLE MAX_ANGLE\n");
        return 2;
    }
    char path[512];
    /* A directory with the controller's files (what `antisway pil --qemu` writes: the
     * settings, the scenario's robot, the fuzzy rules if any), or a file of controllers/
     * built for the paper's robot. */
    snprintf(path, sizeof path, "%s/controller.toml", argv[1]);
    char *controller = slurp(path);
    char *robot = NULL;
    char *fuzzy = NULL;
    if (controller) {
        snprintf(path, sizeof path, "%s/robot.toml", argv[1]);
        robot = slurp(path);
        snprintf(path, sizeof path, "%s/fuzzy.fis", argv[1]);
        fuzzy = slurp(path);
        if (!fuzzy) {
            snprintf(path, sizeof path, "%s/fuzzy.fll", argv[1]);
            fuzzy = slurp(path);
        }
    } else {
        snprintf(path, sizeof path, "controllers/%s", argv[1]);
        controller = slurp(path);
        robot = slurp("robots/paper.toml");
        if (!controller || !robot) {
            printf("pil: cannot read %s/controller.toml, %s or robots/paper.toml\n", argv[1], path);
            return 2;
        }
    }
    antisway_limits limits = {strtod(argv[3], NULL), strtod(argv[4], NULL), strtod(argv[5], NULL)};
    char error[512];
    antisway_controller *c = antisway_controller_new(controller, robot, fuzzy, strtod(argv[2], NULL),
                                                     limits, error, sizeof error);
    if (!c) {
        printf("pil: %s: %s\n", argv[1], error);
        return 1;
    }
    uart_init();
    printf("pil: %s on UART0, waiting for the host\n", argv[1]);
    uint8_t frame[256], out[256];
    size_t n = 0;
    uint32_t seq = 0;
    unsigned long steps = 0;
    /* The last input stepped and the answer sent for it: an input the host sends again (its
     * answer did not arrive) is answered again, not stepped twice. */
    int have_last = 0;
    uint32_t last_input = 0;
    uint8_t last_out[256];
    int32_t last_len = 0;
    for (;;) {
        uint8_t b = uart_read();
        if (n < sizeof frame) frame[n++] = b;
        if (b != 0) continue;
        antisway_link_message m;
        int32_t r = antisway_link_decode(frame, n, &m);
        n = 0;
        if (r < 0) continue; /* a damaged frame is dropped (the host sends it again) */
        if (m.kind == ANTISWAY_LINK_HELLO && m.hello_role == 0) {
            antisway_controller_reset(c); /* a new session */
            have_last = 0;
            uart_write(out, antisway_link_encode_hello(++seq, out, sizeof out));
        } else if (m.kind == ANTISWAY_LINK_CONTROLLER_INPUT && have_last && m.seq == last_input) {
            uart_write(last_out, last_len);
        } else if (m.kind == ANTISWAY_LINK_CONTROLLER_INPUT) {
            antisway_command cmd;
            antisway_controller_step(c, &m.input, &cmd);
            steps++;
            last_len = antisway_link_encode_controller_output(++seq, &cmd, m.seq, last_out,
                                                              sizeof last_out);
            if (last_len < 0) return 3;
            have_last = 1;
            last_input = m.seq;
            uart_write(last_out, last_len);
        } else if (m.kind == ANTISWAY_LINK_COMMAND && m.command_mode == 2) {
            printf("pil: %lu steps, safe-stop: done\n", steps);
            antisway_controller_free(c);
            return 0;
        }
    }
}
