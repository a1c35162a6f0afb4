/* logcan.c - log records cut into CAN frames (see tripatrol/logcan.h and
 * protocol/records.json "can"); the host reassembles them in
 * host/csrc/logcan_reasm.c. */
#include "tripatrol/logcan.h"

int tp_can_frames_for(size_t len)
{
    size_t p;
    if (len < TP_CAN_IN_ID || len > TP_FRAME_MAX_RECORD)
        return 0;
    p = len - TP_CAN_IN_ID;
    if (p <= 8)
        return 1;
    return (int)(1u + (p - TP_CAN_FIRST_DATA + 7u) / 8u);
}

int tp_can_frame_at(const uint8_t *rec, size_t len, int i, tp_can_frame *out)
{
    const int n = tp_can_frames_for(len);
    uint8_t type;
    tp_robot_id robot;
    size_t p, at, chunk, k;

    if (rec == 0 || out == 0 || n == 0 || i < 0 || i >= n)
        return 0;
    type = rec[0];
    if (type == 0 || type > 0x3Fu)
        return 0;
    robot = (tp_robot_id)(((uint16_t)rec[1] << 8) | rec[2]);
    p = len - TP_CAN_IN_ID;
    if (n == 1) {
        out->id = tp_can_id(type, TP_CAN_SINGLE, 0, robot);
        out->dlc = (uint8_t)p;
        for (k = 0; k < 8; k++)
            out->data[k] = k < p ? rec[TP_CAN_IN_ID + k] : 0;
        return 1;
    }
    if (i == 0) {
        out->id = tp_can_id(type, TP_CAN_FIRST, 0, robot);
        out->dlc = 8;
        out->data[0] = (uint8_t)p;
        for (k = 0; k < TP_CAN_FIRST_DATA; k++)
            out->data[1 + k] = rec[TP_CAN_IN_ID + k];
        return 1;
    }
    at = TP_CAN_IN_ID + TP_CAN_FIRST_DATA + 8u * (size_t)(i - 1);
    chunk = len - at < 8u ? len - at : 8u;
    out->id = tp_can_id(type, TP_CAN_NEXT, (uint8_t)i, robot);
    out->dlc = (uint8_t)chunk;
    for (k = 0; k < 8; k++)
        out->data[k] = k < chunk ? rec[at + k] : 0;
    return 1;
}

int tp_can_segment(const uint8_t *rec, size_t len, tp_can_frame *out, int max)
{
    const int n = tp_can_frames_for(len);
    int i;
    if (rec == 0 || n == 0 || n > max)
        return 0;
    for (i = 0; i < n; i++)
        if (!tp_can_frame_at(rec, len, i, &out[i]))
            return 0;
    return n;
}
