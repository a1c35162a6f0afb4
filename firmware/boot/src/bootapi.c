/* bootapi.c - the loader's exported table (tripatrol/bootapi.h). */
#include "tripatrol/bootapi.h"

#include <stddef.h>

/* On the robot (32-bit pointers) the struct is the table boot.json lays
 * out: its first entry, a middle one, its last, its size. */
#define BOOTAPI_WIDE (sizeof(void (*)(void)) != 4u)
typedef char
    bootapi_layout_check[(BOOTAPI_WIDE ||
                          (offsetof(tp_bootapi, sha256_init) == TP_BOOTAPI_OFF_SHA256_INIT &&
                           offsetof(tp_bootapi, ed25519_verify) == TP_BOOTAPI_OFF_ED25519_VERIFY &&
                           offsetof(tp_bootapi, keys) == TP_BOOTAPI_OFF_KEYS &&
                           sizeof(tp_bootapi) == TP_BOOTAPI_SIZE))
                             ? 1
                             : -1];

static const uint8_t *bootapi_no_keys(void)
{
    return NULL;
}

const tp_bootapi *tp_bootapi_own(void)
{
    static const tp_bootapi own = TP_BOOTAPI_OWN_INIT(bootapi_no_keys);
    return &own;
}

const tp_bootapi *tp_bootapi_at(uintptr_t addr)
{
    const tp_bootapi *t = (const tp_bootapi *)addr;
    if (t == NULL || t->magic != TP_BOOTAPI_MAGIC || t->version != TP_BOOTAPI_VERSION ||
        t->size != (uint32_t)sizeof(tp_bootapi))
        return NULL;
    return t;
}
