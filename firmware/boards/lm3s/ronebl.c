/* ronebl.c - hand the robot over to the r-one's own boot loader (lm3s.h,
 * tripatrol/ronebl.h, protocol/boot.md). */
#include "lm3s.h"
#include "lm3s_regs.h"
#include "tripatrol/ronebl.h"

void tp_lm3s_ronebl_enter(const tp_flash_ops *f, uint32_t page, uint32_t state, uint32_t subnet)
{
    __asm__ volatile("cpsid i" ::: "memory");
    SYST_CSR = 0;
    /* ronebl never feeds the watchdog: stop it resetting the robot.  The
     * part lets RESEN be cleared (only INTEN sticks; its interrupt stays
     * masked).  QEMU's model ignores every write to the control register
     * once INTEN is set, so the longest load and a cleared interrupt also
     * put its reset 2 x 86 s away: a test under QEMU has minutes. */
    if (SYSCTL_RCGC0 & RCGC0_WDT) {
        WDT_LOCK = WDT_UNLOCK_KEY;
        WDT_CTL &= ~WDT_CTL_RESEN;
        WDT_LOAD = 0xFFFFFFFFu;
        WDT_ICR = 1u;
        WDT_LOCK = 0;
    }
    /* a state that does not read back would leave ronebl blinking "invalid
     * state": start this image again instead */
    if (tp_ronebl_write_state(f, page, state, subnet) != 0)
        tp_lm3s_reset();
    tp_lm3s_jump(TP_RONEBL_BASE);
}
