/* keys.c - the loader's keys and its exported table (board.h).
 *
 * The table (protocol/boot.json "bootapi") sits at the map's bootapi
 * address (the linker script's .tp_bootapi): an application calls the
 * loader's SHA-256, SHA-512 and Ed25519 verifier through it, and asks it
 * which key list is in force.  The key pages exist on the LM3S8962 only:
 * QEMU models no flash writes, so a loader under QEMU takes no key update. */
#include "board.h"

#include "tripatrol/bootproto.h"

void tpboot_keystore(tp_keystore *ks)
{
    ks->own = tpboot_key_block;
#if TPBOOT_QEMU
    ks->page_addr[0] = ks->page_addr[1] = 0;
    ks->page_mem[0] = ks->page_mem[1] = 0;
#else
    ks->page_addr[0] = TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0;
    ks->page_addr[1] = TP_MAP_TPBOOT_LM3S8962_KEY_PAGE1;
    /* flash is memory: the pages are read in place */
    ks->page_mem[0] = (const uint8_t *)(uintptr_t)TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0;
    ks->page_mem[1] = (const uint8_t *)(uintptr_t)TP_MAP_TPBOOT_LM3S8962_KEY_PAGE1;
#endif
    tp_keystore_load(ks);
}

/* what the table's `keys` gives an application: read from flash again,
 * the loader's RAM being the application's by then */
const uint8_t *tpboot_keys(void)
{
    tp_keystore ks;
    tpboot_keystore(&ks);
    return ks.current;
}

__attribute__((section(".tp_bootapi"), used)) const tp_bootapi tpboot_api =
    TP_BOOTAPI_OWN_INIT(tpboot_keys);
