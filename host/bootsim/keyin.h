/* keyin.h - the lab key of a host program (tpboot-host, swarm-host) from
 * its standard input: the key's raw bytes, to the end of the input.
 *
 * Never from the command line, where `ps` shows it, and never from a key
 * file read here: key files have one format and one reader, the host's
 * (host/tripatrol/image/keyfile.py), and whoever starts the program reads
 * the file with it and writes the bytes (by hand: `xxd -r -p lab.key |`). */
#ifndef TP_BOOTSIM_KEYIN_H
#define TP_BOOTSIM_KEYIN_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "tripatrol/bootproto.h"

/* Read the key into key[TP_SIG_KEY_MAX]: its length, or 0 when standard
 * input does not hold TP_SIG_KEY_MIN..TP_SIG_KEY_MAX bytes. */
static size_t keyin_read(uint8_t *key)
{
    uint8_t buf[TP_SIG_KEY_MAX + 1];
    size_t n = 0, k;
    while (n < sizeof buf && (k = fread(buf + n, 1, sizeof buf - n, stdin)) > 0)
        n += k;
    if (n < TP_SIG_KEY_MIN || n > TP_SIG_KEY_MAX)
        n = 0;
    else
        memcpy(key, buf, n);
    memset(buf, 0, sizeof buf);
    return n;
}

#endif
