/*
 * mcapwalk.h - the messages of a log file's MCAP chunk, found fast (host
 * only; tripatrol.logs.mcapio.read_raw drives it, which reads everything
 * else of the file).
 *
 * A decompressed chunk is a run of MCAP records (opcode u8, length u64
 * little-endian, body); a Message record's body starts with its channel
 * id (u16), sequence (u32), log time (u64) and publish time (u64), then
 * its data (the MCAP specification).  A robot's hour is some 20,000
 * messages: walked here, not one by one in Python.
 */
#ifndef TRIPATROL_MCAPWALK_H
#define TRIPATROL_MCAPWALK_H

#include <stddef.h>
#include <stdint.h>

/* What to do with a channel's messages (kind[channel id]). */
#define TP_MCAP_STOP 0 /* give them to the caller */
#define TP_MCAP_TAKE 1 /* note them (off, len, t) */
#define TP_MCAP_SKIP 2 /* step over them */

/* The walk could not go on: a record runs past the end (or is too short
 * for its head), or a Message is shorter than a Message's head. */
#define TP_MCAP_ECUT (-1)

/* Walk the records in buf[at..len): a Message of a TAKE channel appends
 * the offset of its data in buf, its length and its log time to
 * off/rlen/t (at [*n], *n counting up, at most cap); one of a SKIP channel
 * and records other than Message, Channel and Schema are stepped over;
 * any other record (a Channel, a Schema, a Message of a STOP channel)
 * stops the walk there, for the caller to read.  Returns the offset of
 * that record, len at the end, TP_MCAP_ECUT; or, when the arrays are full,
 * the offset of the Message that did not fit (*n == cap). */
long long tp_mcap_walk(const uint8_t *buf, size_t len, size_t at, const uint8_t *kind,
                       uint64_t *off, uint32_t *rlen, int64_t *t, size_t cap, size_t *n);

#endif /* TRIPATROL_MCAPWALK_H */
