/* lm3s_flash_model.c - register-level model of the LM3S flash controller
 * (see lm3s_flash_model.h).  Its constants are written here again from the
 * data sheet on purpose: the driver's header is not used, so a wrong
 * address or bit in the driver shows up as a failure. */
#include "lm3s_flash_model.h"

#include <stdio.h>
#include <string.h>

#define R_FMA 0x400FD000u
#define R_FMD 0x400FD004u
#define R_FMC 0x400FD008u
#define R_FCRIS 0x400FD00Cu
#define R_FCIM 0x400FD010u
#define R_FCMISC 0x400FD014u
#define R_USECRL 0x400FE140u

#define KEY 0xA442u
#define C_WRITE 0x1u
#define C_ERASE 0x2u
#define C_MERASE 0x4u
#define C_COMT 0x8u
#define ARIS 0x1u
#define PRIS 0x2u
#define PAGE 1024u

static tp_lm3s_flash_model *attached;

static void mis(tp_lm3s_flash_model *m, int kind, const char *what, uint32_t v)
{
    m->misuse[kind]++;
    if (!m->quiet)
        fprintf(stderr, "lm3s_flash_model: misuse: %s (0x%08x)\n", what, (unsigned)v);
}

void tp_lm3s_flash_model_reset(tp_lm3s_flash_model *m, uint8_t *mem, uint32_t size)
{
    memset(m, 0, sizeof *m);
    m->mem = mem;
    m->size = size;
    m->busy_reads = 3;
    m->usecrl = 0x31u; /* the reset value: 50 MHz */
    m->usecrl_expect = 49u;
    memset(mem, 0xFF, size);
}

void tp_lm3s_flash_model_attach(tp_lm3s_flash_model *m)
{
    attached = m;
}

unsigned tp_lm3s_flash_model_misuse_total(const tp_lm3s_flash_model *m)
{
    unsigned t = 0;
    int k;
    for (k = 0; k < TP_LM3S_FMIS_COUNT; k++)
        t += m->misuse[k];
    return t;
}

static int violates(const tp_lm3s_flash_model *m, uint32_t addr)
{
    return addr >= m->size || (addr >= m->prot_lo && addr < m->prot_hi);
}

/* The operation in progress takes effect (when its bit clears). */
static void finish(tp_lm3s_flash_model *m)
{
    const uint32_t a = m->op_addr;
    if (m->op == C_ERASE) {
        const uint32_t page = a & ~(PAGE - 1u);
        if (violates(m, page)) {
            m->fcris |= ARIS;
            m->violations++;
        } else {
            memset(m->mem + page, 0xFF, PAGE);
            m->erases++;
            m->fcris |= PRIS;
        }
    } else if (m->op == C_WRITE) {
        const uint32_t w = a & ~3u;
        if (violates(m, w)) {
            m->fcris |= ARIS;
            m->violations++;
        } else {
            uint32_t old = (uint32_t)m->mem[w] | (uint32_t)m->mem[w + 1] << 8 |
                           (uint32_t)m->mem[w + 2] << 16 | (uint32_t)m->mem[w + 3] << 24;
            uint32_t now = old & m->op_data; /* bits only go 1 -> 0 */
            if (m->op_data & ~old)
                mis(m, TP_LM3S_FMIS_OVERPROG, "program sets a 0 bit back to 1", w);
            m->mem[w] = (uint8_t)now;
            m->mem[w + 1] = (uint8_t)(now >> 8);
            m->mem[w + 2] = (uint8_t)(now >> 16);
            m->mem[w + 3] = (uint8_t)(now >> 24);
            m->programs++;
            m->fcris |= PRIS;
        }
    } else if (m->op == C_MERASE) {
        memset(m->mem, 0xFF, m->size);
        m->fcris |= PRIS;
    }
    m->op = 0;
}

static void start(tp_lm3s_flash_model *m, uint32_t v)
{
    const uint32_t bits = v & 0xFu;
    uint32_t bit;
    if ((v >> 16) != KEY) {
        m->no_key++;
        return;
    }
    if (bits == 0)
        return;
    if (bits & (bits - 1u))
        mis(m, TP_LM3S_FMIS_BITS, "more than one FMC command bit", v);
    bit = bits & (0u - bits); /* the lowest one */
    if (m->usecrl != m->usecrl_expect)
        mis(m, TP_LM3S_FMIS_USECRL, "operation with USECRL not set for the clock", m->usecrl);
    if (bit == C_MERASE)
        mis(m, TP_LM3S_FMIS_MERASE, "mass erase", v);
    if ((bit == C_WRITE && (m->fma & 3u)) || (bit == C_ERASE && (m->fma & (PAGE - 1u))))
        mis(m, TP_LM3S_FMIS_ALIGN, "FMA not aligned", m->fma);
    if (bit == C_COMT)
        return; /* committing the protection registers: not modelled */
    m->op = bit;
    m->op_addr = m->fma;
    m->op_data = m->fmd;
    m->busy_left = m->busy_reads;
}

uint32_t tp_lm3s_flash_model_rd(uint32_t addr)
{
    tp_lm3s_flash_model *m = attached;
    switch (addr) {
    case R_FMA:
        return m->fma;
    case R_FMD:
        return m->fmd;
    case R_FMC:
        m->fmc_reads++;
        if (m->op == 0)
            return 0;
        if (!m->stuck) {
            if (m->busy_left == 0) {
                finish(m);
                return 0;
            }
            m->busy_left--;
        }
        return m->op;
    case R_FCRIS:
        return m->fcris;
    case R_FCIM:
        return m->fcim;
    case R_FCMISC:
        return m->fcris & m->fcim;
    case R_USECRL:
        return m->usecrl;
    default:
        mis(m, TP_LM3S_FMIS_OFFSET, "read of no register", addr);
        return 0;
    }
}

void tp_lm3s_flash_model_wr(uint32_t addr, uint32_t v)
{
    tp_lm3s_flash_model *m = attached;
    if (m->op != 0 && (addr == R_FMA || addr == R_FMD || addr == R_FMC))
        mis(m, TP_LM3S_FMIS_BUSY, "written during an operation", addr);
    switch (addr) {
    case R_FMA:
        m->fma = v;
        break;
    case R_FMD:
        m->fmd = v;
        break;
    case R_FMC:
        if (m->op == 0)
            start(m, v);
        break;
    case R_FCRIS:
        break; /* read-only */
    case R_FCIM:
        m->fcim = v & 3u;
        break;
    case R_FCMISC:
        m->fcris &= ~(v & 3u);
        break;
    case R_USECRL:
        m->usecrl = v & 0xFFu;
        break;
    default:
        mis(m, TP_LM3S_FMIS_OFFSET, "write of no register", addr);
        break;
    }
}

void tp_lm3s_flash_model_read(uint32_t addr, uint8_t *dst, uint32_t n)
{
    tp_lm3s_flash_model *m = attached;
    uint32_t i;
    /* the array as the bus sees it: past its end the model reads 0 and
     * flags it (on a robot, a bus fault) */
    for (i = 0; i < n; i++) {
        if (addr + i < m->size) {
            dst[i] = m->mem[addr + i];
        } else {
            mis(m, TP_LM3S_FMIS_OFFSET, "read past the array", addr + i);
            dst[i] = 0;
        }
    }
}
