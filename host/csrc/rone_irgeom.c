/* rone_irgeom.c - the r-one's IR as geometry (rone_irgeom.h). */
#include "rone_irgeom.h"

#include <math.h>

#include "rone_ir.h"

double tp_irgeom_wrap(double deg)
{
    deg = fmod(deg, 360.0);
    if (deg > 180.0)
        deg -= 360.0;
    if (deg <= -180.0)
        deg += 360.0;
    return deg;
}

uint8_t tp_irgeom_cone(double dir, double axis0, double half)
{
    uint8_t bits = 0;
    unsigned k;
    for (k = 0; k < 8; k++)
        if (fabs(tp_irgeom_wrap(dir - (axis0 + 45.0 * k))) <= half)
            bits |= (uint8_t)(1u << k);
    return bits;
}

double tp_irgeom_reach_mm(double duty)
{
    /* the r-one's range table: power -> mm */
    static const double pw[] = {0, 80, 100, 120, 140, 160, 180, 200, 220, 240, 255};
    static const double mm[] = {0, 120, 282, 553, 823, 1093, 1364, 1634, 1904, 2174, 2445};
    unsigned k;
    if (duty <= 0)
        return 0;
    for (k = 1; k < 11; k++) {
        const double d0 = k == 1 ? 0 : (pw[k - 1] + 1) / 512.0, d1 = (pw[k] + 1) / 512.0;
        if (duty <= d1 || k == 10)
            return mm[k - 1] + (mm[k] - mm[k - 1]) * (duty - d0) / (d1 - d0);
    }
    return 0;
}

double tp_irgeom_duty(unsigned power)
{
    return power == 0 ? 0.0 : (power + 1) / 512.0;
}

uint32_t tp_irgeom_range_bits(double d_mm)
{
    uint32_t bits = 0;
    unsigned s;
    for (s = 0; s < TP_RONE_IR_RANGE_SLOTS; s++) {
        const uint8_t p = tp_rone_ir_slot_power(s);
        if (p != 0 && tp_irgeom_reach_mm(tp_irgeom_duty(p)) >= d_mm)
            bits |= 1u << s;
    }
    return bits;
}
