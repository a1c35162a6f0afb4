/* ronebl.c - handing a robot over to the r-one's own boot loader (tripatrol/ronebl.h). */
#include "tripatrol/ronebl.h"

#include "tripatrol/logrec.h"

#define RONEBL_STATE_OFF (TP_RONEBL_STATE_WORD - TP_RONEBL_STATE_PAGE)
#define RONEBL_SUBNET_OFF (TP_RONEBL_SUBNET_WORD - TP_RONEBL_STATE_PAGE)
#define RONEBL_PACKET 32u
/* the PROGRAM_TIME types of every r-one version (V14, V13, V12, V9) */
#define RONEBL_PROGRAM_TIME_FIRST 0x3Cu

uint32_t tp_ronebl_state_of(uint8_t mode)
{
    switch (mode) {
    case TP_LOG_LOADER_XMODEM:
        return TP_RONEBL_STATE_XMODEM;
    case TP_LOG_LOADER_HOST:
        return TP_RONEBL_STATE_HOST;
    case TP_LOG_LOADER_RECEIVE:
        return TP_RONEBL_STATE_RECEIVE;
    case TP_LOG_LOADER_LIMBO:
        return TP_RONEBL_STATE_LIMBO;
    default:
        return 0;
    }
}

static uint32_t ronebl_word(const tp_flash_ops *f, uint32_t addr)
{
    uint8_t b[4];
    f->read(f->ctx, addr, b, 4);
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

int tp_ronebl_write_state(const tp_flash_ops *f, uint32_t page, uint32_t state, uint32_t subnet)
{
    if (f == NULL || f->erase == NULL || f->program == NULL || f->read == NULL)
        return -1;
    if (f->erase(f->ctx, page) != 0 || f->program(f->ctx, page + RONEBL_STATE_OFF, state) != 0 ||
        f->program(f->ctx, page + RONEBL_SUBNET_OFF, subnet) != 0)
        return -1;
    if (ronebl_word(f, page + RONEBL_STATE_OFF) != state ||
        ronebl_word(f, page + RONEBL_SUBNET_OFF) != subnet)
        return -1;
    return 0;
}

int tp_ronebl_program_time(const uint8_t *pkt, size_t len, uint16_t id, uint8_t subnet)
{
    uint8_t type, from;
    if (pkt == NULL || len != RONEBL_PACKET)
        return 0;
    type = (uint8_t)(pkt[0] & TP_RONEBL_RADIO_TYPE_MASK);
    from = (uint8_t)(pkt[0] >> TP_RONEBL_RADIO_SUBNET_SHIFT);
    if (type < RONEBL_PROGRAM_TIME_FIRST)
        return 0;
    if (type == TP_RONEBL_TYPE_PROGRAM_TIME && (from == 0 || from == subnet) && id >= pkt[1] &&
        id <= pkt[2])
        return 1 + TP_LOG_LOADER_RECEIVE;
    return 1 + TP_LOG_LOADER_LIMBO;
}
