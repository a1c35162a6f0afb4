/* main.c - the r-one-class LM3S8962 board: one tp_robot over the LM3S
 * board layer (firmware/boards/lm3s) and the drivers (board.h); with
 * BOARD_REFLASH, a robot that leaves its patrol for a swarm re-flash
 * (reflash.c) and then resets into the boot loader. */
#include <string.h>

#include "board.h"
#include "ir.h"
#include "lm3s.h"
#include "lm3s_regs.h"
#include "motion.h"
#include "nrf24l01.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/robot.h"
#include "tripatrol/ronebl.h"

static tp_rxq ir_rx, radio_rx;
/* Each queue sized for its channel: beacons are short and one a neighbour
 * per round; radio packets are long and up to TP_RADIO_TX_MAX a neighbour. */
static uint8_t ir_rx_buf[TP_RXQ_BYTES(BOARD_IR_SLOTS, TP_IR_PAYLOAD_MAX)];
#if BOARD_REFLASH
/* The re-flash state takes the place of the robot and its radio queue's
 * storage: 8 KB of RAM do not hold both, and a robot does not patrol while
 * it re-flashes (it resets at the end).  patrolling says which one lives;
 * once 0 nothing touches the robot again. */
static union {
    struct {
        tp_robot robot;
        uint8_t radio_rx_buf[TP_RXQ_BYTES(BOARD_RADIO_SLOTS, TP_RADIO_PAYLOAD_MAX)];
    } p;
    board_rf rf;
} mem;
#define ROBOT (&mem.p.robot)
#define RADIO_RX_BUF (mem.p.radio_rx_buf)
static volatile uint8_t patrolling = 1;
/* re-flash messages: while patrolling a few slots (an ANNOUNCE is all that
 * matters), then the re-flash state's */
static tp_rxq rf_rx;
static uint8_t rf_patrol_buf[TP_RXQ_BYTES(BOARD_RF_PATROL_SLOTS, TP_RF_MSG_MAX)];
static uint32_t running_version, board_sysclk;
static tp_robot_id board_id;
#define RF_QUEUE_EMPTY (tp_rxq_count(&rf_rx) == 0)
#else
static tp_robot robot;
static uint8_t radio_rx_buf[TP_RXQ_BYTES(BOARD_RADIO_SLOTS, TP_RADIO_PAYLOAD_MAX)];
#define ROBOT (&robot)
#define RADIO_RX_BUF radio_rx_buf
#define patrolling 1
#define RF_QUEUE_EMPTY 1
#endif
static tp_lm3s_uart uart0;
static tp_lm3s_rounds rounds;

#if BOARD_PROFILE_PERIOD > 0
static uint32_t prof_last, prof_max, prof_min = 0xFFFFFFFFu;
#endif

/* Sizes for the size report (tools/size_report.py): a
 * section the linker keeps in the ELF file but never loads. */
__attribute__((section(".tp_sizes"), used)) static const uint32_t board_sizes[] = {
    0x54505A31u, /* "TPZ1" */
    sizeof(tp_robot),    sizeof(tp_node),          sizeof(tp_logger),
    TP_LOG_RING,         sizeof(tp_frame_decoder), sizeof(((tp_robot *)0)->rx) + sizeof(tp_outbox),
    BOARD_IR_SLOTS,      BOARD_RADIO_SLOTS,        sizeof(tp_lm3s_uart),
    TP_LM3S_UART_TX_LEN, TP_LM3S_UART_RX_LEN};

/* ---- interrupts ---------------------------------------------------------- */
void tp_lm3s_isr_uart0(void)
{
    tp_lm3s_uart_isr(&uart0);
}

static void board_tick(void *ctx)
{
    if (patrolling)
        tp_lm3s_rounds_tick((tp_lm3s_rounds *)ctx);
    board_motors_tick(); /* the motor driver's 1 ms tick (motion.h) */
    board_msp430_tick(); /* the bottom board: one byte a millisecond */
}

static int board_beacon_out(void *ctx, const uint8_t *data, uint8_t len)
{
    (void)ctx;
    return board_ir_transmit(data, len);
}

static void board_motion_start_port(void *ctx, const tp_move *m)
{
    (void)ctx;
    board_motion_start(m);
}

/* The fault hook: one TEXT record at ERROR on UART0, by polling. */
static void board_fault(const tp_lm3s_fault *f)
{
#if BOARD_REFLASH
    if (!patrolling) {
        tp_lm3s_fault_emit(f, UART_BASE(0), board_id, 0, 0);
        return;
    }
#endif
    tp_lm3s_fault_emit(f, UART_BASE(0), ROBOT->log.robot, tp_node_now(&ROBOT->node),
                       ROBOT->log.seq);
}

/* ---- the hand-over to the r-one's own loader (loader.c) ---------------------- */
void board_quiet(void)
{
    /* nothing moves or transmits while the other program starts */
    board_motors_stop();
}

#if BOARD_RONEBL && BOARD_RADIO
/* The r-one loader's radio PROGRAM_TIME (the radio driver's hook for
 * packets that are not tripatrol's, in its interrupt): the main loop hands
 * the robot over, RECEIVE when this robot is one the host programs, else
 * LIMBO (tripatrol/ronebl.h). */
static volatile uint8_t loader_asked; /* 1 + the mode, 0: none */
static tp_robot_id loader_id;

static void board_program_time(void *ctx, const uint8_t *pkt)
{
    const int mode = tp_ronebl_program_time(pkt, TP_NRF_PAYLOAD, loader_id, BOARD_RONE_SUBNET);
    (void)ctx;
    if (mode && !loader_asked)
        loader_asked = (uint8_t)mode;
}
#define LOADER_ASKED (loader_asked != 0)
#else
#define LOADER_ASKED 0
#endif

/* The image as it is in flash: its length as linked and the CRC-32 the
 * HELLO record reports, so a host that flashed it can tell a doubled or
 * shifted block from the image it sent. */
extern const uint8_t __flash_start[], __flash_used[];

static void board_image(tp_robot_cfg *cfg)
{
    cfg->image_len = (uint32_t)(uintptr_t)__flash_used;
    cfg->image_crc = tp_crc32(0, __flash_start, cfg->image_len);
}

/* ---- identity and deployment ----------------------------------------------- */
__attribute__((weak)) tp_robot_id board_robot_id(void)
{
    uint8_t mac[6];
    if (tp_lm3s_mac(mac) && mac[5] != 0)
        return mac[5];
    return BOARD_DEFAULT_ID;
}

__attribute__((weak)) void board_deploy(tp_robot *r)
{
    (void)r;
}

static void host_bytes(void *ctx, const uint8_t *data, size_t len)
{
    tp_lm3s_random_stir(tp_lm3s_cycles());
    tp_robot_host_bytes((tp_robot *)ctx, data, len);
}

/* ---- text records ------------------------------------------------------------ */
static size_t put_text(char *buf, size_t at, const char *s)
{
    while (*s && at < TP_LOG_TEXT_TEXT_MAX)
        buf[at++] = *s++;
    return at;
}

static size_t put_u32(char *buf, size_t at, uint32_t v)
{
    char d[10];
    int n = 0;
    do {
        d[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v);
    while (n > 0 && at < TP_LOG_TEXT_TEXT_MAX)
        buf[at++] = d[--n];
    return at;
}

__attribute__((noinline)) static void log_text(uint8_t level, const char *const *parts,
                                               const uint32_t *values, int n)
{
    char buf[120];
    size_t at = 0;
    int i;
    for (i = 0; i < n && at < sizeof buf - 12; i++) {
        at = put_text(buf, at, parts[i]);
        at = put_u32(buf, at, values[i]);
    }
    (void)tp_logger_text(&ROBOT->log, tp_node_now(&ROBOT->node), level, buf, at);
}

#if BOARD_REFLASH
/* ---- the swarm re-flash ------------------------------------------------------ */
static void host_bytes_dropped(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    (void)data;
    (void)len;
}

/* The patrol stops for good: first nothing may touch the robot's memory
 * (the round tick, the motion callback, patrol messages), then the
 * re-flash state is laid over it (the announcement is reflash.c's). */
__attribute__((noinline)) static void board_leave_patrol(void)
{
    static const char *const parts[] = {"reflash version=", " running="};
    uint32_t v[2];
    v[0] = board_reflash_offered();
    v[1] = running_version;
    log_text(TP_LOG_INFO, parts, v, 2); /* the last record, if the UART has room */
    tp_robot_drain_log(ROBOT);
    board_motors_stop(); /* a re-flashing robot does not move */
    tp_lm3s_irq_off();
    patrolling = 0;
    board_radio_patrol_off();
    (void)tp_rxq_init(&rf_rx, mem.rf.q_buf, BOARD_RF_SLOTS, TP_RF_MSG_MAX);
    tp_lm3s_irq_on();
    if (board_reflash_start(&mem.rf, board_sysclk, board_id, running_version, tp_lm3s_millis()) !=
        0)
        tp_lm3s_reset();
}

/* While patrolling: do the re-flash messages make an announcement worth
 * leaving the patrol for? */
static void board_offer(void)
{
    const tp_rxq_msg *m;
    while ((m = tp_rxq_peek(&rf_rx, 0)) != NULL) {
        const int worth = board_reflash_worth(running_version, m->data, m->len, tp_lm3s_millis());
        tp_rxq_release(&rf_rx, 1);
        if (worth) {
            board_leave_patrol();
            return;
        }
    }
}

/* The re-flash's main loop; it ends in a reset (into the loader: it
 * installs a staged image, else runs the old one again). */
__attribute__((noreturn)) static void board_reflash_loop(tp_port_send radio)
{
    for (;;) {
        tp_lm3s_wdt_feed();
        tp_lm3s_uart_rx_deliver(&uart0, host_bytes_dropped, NULL);
        board_radio_poll(); /* every pass: a missed edge would stall the transfer */
        if (board_reflash_step(&mem.rf, &rf_rx, &radio) != TP_RFN_BUSY)
            tp_lm3s_reset();
        /* SysTick wakes it every millisecond: the report slots' clock */
        tp_lm3s_irq_off();
        if (tp_rxq_count(&rf_rx) == 0)
            tp_lm3s_wfi();
        tp_lm3s_irq_on();
    }
}
#endif

/* ---- main ---------------------------------------------------------------------- */
int main(void)
{
    tp_robot_cfg cfg;
    tp_port port;
    uint32_t sysclk, polls = 0, resc;
    tp_robot_id id;

    resc = SYSCTL_RESC;
    SYSCTL_RESC = 0; /* the next boot sees only its own cause */
    sysclk = tp_lm3s_clock_init(TP_LM3S_XTAL_8MHZ, 8000000u, &polls);
    tp_lm3s_uart_init(&uart0, 0, sysclk, BOARD_BAUD);
    tp_lm3s_fault_hook = board_fault;

    id = board_robot_id();
#if BOARD_REFLASH
    board_id = id;
    board_sysclk = sysclk;
    running_version = board_reflash_running(sysclk);
#endif
    {
        uint8_t mac[6] = {0};
        (void)tp_lm3s_mac(mac);
        tp_lm3s_random_seed((uint32_t)id ^ ((uint32_t)mac[3] << 8) ^ ((uint32_t)mac[4] << 16) ^
                            ((uint32_t)mac[2] << 24));
    }

    (void)tp_rxq_init(&ir_rx, ir_rx_buf, BOARD_IR_SLOTS, TP_IR_PAYLOAD_MAX);
    (void)tp_rxq_init(&radio_rx, RADIO_RX_BUF, BOARD_RADIO_SLOTS, TP_RADIO_PAYLOAD_MAX);
    memset(&port, 0, sizeof port);
    port.ir_rx = &ir_rx;
    port.ir.send = tp_lm3s_beacon_send;
    port.ir.ctx = &rounds;
    port.motion.start = board_motion_start_port;
    port.log.room = tp_lm3s_uart_room;
    port.log.write = tp_lm3s_uart_write;
    port.log.ctx = &uart0;
    port.random.get = tp_lm3s_random_get;
    port.clock_ms.get = tp_lm3s_clock_ms;
#if BOARD_REFLASH
    (void)tp_rxq_init(&rf_rx, rf_patrol_buf, BOARD_RF_PATROL_SLOTS, TP_RF_MSG_MAX);
    if (board_radio_init(&port, &radio_rx, &rf_rx, sysclk) == 0)
        port.radio_rx = &radio_rx;
#elif BOARD_RADIO
    if (board_radio_init(&port, &radio_rx, NULL, sysclk) == 0)
        port.radio_rx = &radio_rx;
#endif
#if BOARD_CAN
    (void)board_can_init(&port, sysclk);
#endif
    (void)board_msp430_init(sysclk);

    if (board_loader_init(&port, &uart0, sysclk) == 0) {
#if BOARD_RONEBL && BOARD_RADIO
        loader_id = id;
        board_radio_on_foreign(board_program_time, NULL);
#endif
    }

    tp_robot_cfg_default(&cfg, id, BOARD_ROLE);
    cfg.round_ms = BOARD_ROUND_MS;
    board_image(&cfg);
    if (tp_robot_init(ROBOT, &cfg, &port) != TP_NODE_OK)
        tp_lm3s_reset();
    board_deploy(ROBOT);
    {
        static const char *const parts[] = {"boot resc=", " sysclk=", " pll_polls=", " id="};
        uint32_t v[4];
        v[0] = resc;
        v[1] = sysclk;
        v[2] = polls;
        v[3] = id;
        log_text(TP_LOG_INFO, parts, v, 4);
    }

    board_ir_init(&ir_rx);
    board_motion_init();
    board_motion_init_nav();
    tp_lm3s_rounds_init(&rounds, ROBOT, BOARD_ROUND_MS);
    rounds.transmit = board_beacon_out;
    rounds.random = port.random;
    tp_lm3s_wdt_init(sysclk); /* reset after 2 s without a feed */
    tp_lm3s_tick_init(sysclk, board_tick, &rounds);
    tp_lm3s_irq_on();

    for (;;) {
        int ran;
#if BOARD_PROFILE_PERIOD > 0
        uint32_t c0 = tp_lm3s_cycles();
#endif
        tp_lm3s_wdt_feed();
        tp_lm3s_uart_rx_deliver(&uart0, host_bytes, ROBOT);
        if (patrolling) {
            board_motion_poll();
            if (tp_robot_due(ROBOT)) /* the navigation's verdict goes into this round */
                tp_robot_move_ended(ROBOT, board_motion_round());
        }
        ran = tp_robot_poll(ROBOT);
        if (ran)
            board_radio_poll(); /* once a round: an edge the IRQ line never gave */
#if BOARD_RONEBL && BOARD_RADIO
        if (LOADER_ASKED)
            tp_robot_enter_loader(ROBOT, (uint8_t)(loader_asked - 1u), "radio");
#endif
#if BOARD_REFLASH
        /* every pass, not once a round: a batch is dense */
        board_offer();
        if (!patrolling)
            board_reflash_loop(port.radio);
#endif
#if BOARD_PROFILE_PERIOD > 0
        if (ran) {
            prof_last = tp_lm3s_cycles() - c0;
            if (ROBOT->stats.rounds > 1) { /* round 1 also sends the boot records */
                if (prof_last > prof_max)
                    prof_max = prof_last;
                if (prof_last < prof_min)
                    prof_min = prof_last;
            }
            if (ROBOT->stats.rounds % BOARD_PROFILE_PERIOD == 0) {
                static const char *const parts[] = {
                    "prof rounds=",   " cycles_last=", " cycles_min=", " cycles_max=",
                    " stack_unused=", " beacons=",     " late=",       " ms="};
                uint32_t v[8];
                v[0] = ROBOT->stats.rounds;
                v[1] = prof_last;
                v[2] = prof_min;
                v[3] = prof_max;
                v[4] = tp_lm3s_stack_unused();
                v[5] = rounds.sent;
                v[6] = ROBOT->stats.late;
                v[7] = tp_lm3s_millis();
                log_text(TP_LOG_INFO, parts, v, 8);
                tp_robot_drain_log(ROBOT);
            }
        }
#endif
#if BOARD_FAULT_ROUND > 0
        if (ROBOT->stats.rounds >= BOARD_FAULT_ROUND && ROBOT->log.used == 0 &&
            tp_lm3s_uart_room(&uart0) == TP_LM3S_UART_TX_LEN - 1u)
            __asm__ volatile("udf #0"); /* a deliberate UsageFault (test) */
#endif
#if BOARD_HANG_ROUND > 0
        if (ROBOT->stats.rounds >= BOARD_HANG_ROUND && ROBOT->log.used == 0 &&
            tp_lm3s_uart_room(&uart0) == TP_LM3S_UART_TX_LEN - 1u)
            for (;;) /* a deliberate hang (test): the watchdog resets */
                ;
#endif
        (void)ran;
        /* sleep until an interrupt, unless a round or host bytes wait (an
         * interrupt taken between the test and the wfi still wakes it:
         * PRIMASK holds it pending) */
        tp_lm3s_irq_off();
        if (!tp_robot_due(ROBOT) && uart0.rx_head == uart0.rx_tail && RF_QUEUE_EMPTY &&
            !LOADER_ASKED)
            tp_lm3s_wfi();
        tp_lm3s_irq_on();
    }
}
