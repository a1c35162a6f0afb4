/* test_rb_console.c - the ronebl stand-in's start: the state word, the
 * banners (each LF sent as LF CR), the HOST mode's dialogue; and its
 * CRC-32 against vectors computed here by a bitwise loop. */
#include "rbrig.h"

/* ---- CRC-32, MSB first, poly 0x04C11DB7, init 0, no xor: written here
 * bit by bit, independently of the stand-in's nibble table ----------------- */
static uint32_t bitwise_crc(const uint8_t *p, size_t n)
{
    uint32_t crc = 0;
    size_t i;
    int b;
    for (i = 0; i < n; i++)
        for (b = 7; b >= 0; b--) {
            const uint32_t in = (uint32_t)(p[i] >> b) & 1u;
            const uint32_t top = crc >> 31;
            crc <<= 1;
            if (top ^ in)
                crc ^= 0x04C11DB7u;
        }
    return crc;
}

static void test_crc32_vectors(void)
{
    static uint8_t buf[4096];
    uint32_t i, seed = 1;
    /* the catalogue's CRC-32/POSIX check value 0x765E7680 is this CRC with a
     * final xor: without it, 0x89A1897F */
    CHECK_EQ(rb_crc32(0, (const uint8_t *)"123456789", 9), 0x89A1897Fu);
    CHECK_EQ(bitwise_crc((const uint8_t *)"123456789", 9), 0x89A1897Fu);
    /* not zlib's: zlib's crc32("123456789") is 0xCBF43926 */
    CHECK(rb_crc32(0, (const uint8_t *)"123456789", 9) != 0xCBF43926u);
    for (i = 0; i < sizeof buf; i++) {
        seed = seed * 1103515245u + 12345u;
        buf[i] = (uint8_t)(seed >> 16);
    }
    for (i = 0; i <= sizeof buf; i += 509)
        CHECK_EQ(rb_crc32(0, buf, i), bitwise_crc(buf, i));
    /* fed in two parts, the same */
    CHECK_EQ(rb_crc32(rb_crc32(0, buf, 1000), buf + 1000, 3096), bitwise_crc(buf, 4096));
    /* an erased segment */
    memset(buf, 0xFF, sizeof buf);
    CHECK_EQ(rb_crc32(0, buf, 4096), bitwise_crc(buf, 4096));
}

static void test_crc_table_of_the_program_area(void)
{
    rig *r = rig_new();
    uint32_t t[RB_TABLE_WORDS], s;
    uint8_t le[4 * RB_SEGMENTS];
    for (s = 0; s < RB_PROGRAM_SIZE; s++)
        r->mem[s] = (uint8_t)(s ^ (s >> 8));
    r->mem[RB_PROGRAM_SIZE] = 0x00; /* ronebl's own bytes are not in the table */
    rb_crc_table(&r->sf.ops, t);
    for (s = 0; s < RB_SEGMENTS; s++) {
        CHECK_EQ(t[s], bitwise_crc(r->mem + s * 4096u, 4096));
        le[4 * s] = (uint8_t)t[s];
        le[4 * s + 1] = (uint8_t)(t[s] >> 8);
        le[4 * s + 2] = (uint8_t)(t[s] >> 16);
        le[4 * s + 3] = (uint8_t)(t[s] >> 24);
    }
    CHECK_EQ(t[RB_SEGMENTS], bitwise_crc(le, sizeof le)); /* over the little-endian words */
    CHECK_EQ(RB_TABLE_BYTES, 236);
    CHECK_EQ(RB_SUBS, 147);
    CHECK_EQ(RB_LAST_BYTES, 8);
    CHECK_EQ((RB_TABLE_BYTES + RB_DATA - 1) / RB_DATA, RB_CHUNKS);
    free(r);
}

/* ---- the state word ---------------------------------------------------------- */
static void test_banners_by_state_with_lf_cr(void)
{
    rig *r = rig_new();
    rig_start(r, TP_RONEBL_STATE_RECEIVE, 1, 42);
    CHECK_STR(rig_text(r), "Bootloader radio receiver mode\n\rID = 42\n\r\n\rLocal CRC computed\n\r");
    CHECK_EQ(r->l.mode, RB_M_REMOTE);
    rig_start(r, TP_RONEBL_STATE_LIMBO, 1, 7);
    CHECK_STR(rig_text(r), "Bootloader radio limbo mode\n\rID = 7\n\r\n\rLocal CRC computed\n\r");
    CHECK_EQ(r->l.mode, RB_M_LIMBO);
    rig_start(r, TP_RONEBL_STATE_BOOT, 1, 7); /* defined, used by nobody: invalid */
    CHECK_STR(rig_text(r), "Error: invalid bootloader state\n\r\n\r");
    CHECK_EQ(r->l.mode, RB_M_INVALID);
    rig_wait(r, 3000);
    CHECK_EQ(r->l.mode, RB_M_INVALID); /* for ever */
    free(r);
}

static void test_erased_state_page_is_invalid(void)
{
    rig *r = rig_new();
    rb_start(&r->l, &r->sf.ops, 1, 0, &r->out);
    CHECK_STR(rig_text(r), "Error: invalid bootloader state\n\r\n\r");
    free(r);
}

static void test_normal_rewrites_normal_and_resets_silently(void)
{
    rig *r = rig_new();
    const uint32_t erases = (rig_start(r, TP_RONEBL_STATE_NORMAL, 3, 1), r->sf.erases);
    CHECK_EQ(r->out.text_len, 0);
    CHECK_EQ(r->l.mode, RB_M_RESET);
    CHECK_EQ(erases, 2); /* the application's write, then ronebl's again */
    CHECK_EQ(rig_word(r, TP_RONEBL_STATE_WORD), TP_RONEBL_STATE_NORMAL);
    CHECK_EQ(rig_word(r, TP_RONEBL_SUBNET_WORD), 0);
    free(r);
}

/* ---- the HOST mode's dialogue ---------------------------------------------------- */
static const char *PROMPT_SUBNET_2 = "Please select subnet (0 - 3)(default = 2) \n\rSubnet: ";
static const char *PROMPT_RANGE =
    "Please select the range of robot ID to be programmed (default = [1, 255])\n\rstart: ";

static rig *host_rig(uint32_t subnet_word)
{
    rig *r = rig_new();
    rig_start(r, TP_RONEBL_STATE_HOST, subnet_word, 9);
    return r;
}

static void test_dialogue_defaults(void)
{
    rig *r = host_rig(2);
    char want[1024];
    snprintf(want, sizeof want, "Bootloader radio host mode\n\rID = 9\n\r\n\r%s", PROMPT_SUBNET_2);
    CHECK_STR(rig_text(r), want);
    rig_type(r, "\r");
    snprintf(want, sizeof want, "2\n\r%s", PROMPT_RANGE);
    CHECK_STR(rig_text(r), want);
    rig_type(r, "\r");
    CHECK_STR(rig_text(r), "1\n\rend: ");
    rig_type(r, "\n"); /* LF accepts as CR does */
    CHECK_STR(rig_text(r), "255\n\r\n\rLocal CRC computed\n\rBroadcasting PROGRAM TIME command\n\r");
    CHECK_EQ(r->l.mode, RB_M_HOST);
    CHECK_EQ(r->l.subnet, 2);
    CHECK_EQ(r->l.host.id_min, 1);
    CHECK_EQ(r->l.host.id_max, 255);
    free(r);
}

static void test_dialogue_digits_echoed_esc_restarts_others_ignored(void)
{
    rig *r = host_rig(2);
    char want[1024];
    rig_text(r);
    rig_type(r, "3x\x1b" "1\r");
    snprintf(want, sizeof want, "3\n\r1\n\r%s", PROMPT_RANGE);
    CHECK_STR(rig_text(r), want);
    CHECK_EQ(r->l.dlg.subnet, 1);
    rig_type(r, "12\r200\r");
    CHECK_STR(rig_text(r), "12\n\rend: 200\n\r\n\rLocal CRC computed\n\rBroadcasting PROGRAM TIME command\n\r");
    CHECK_EQ(r->l.host.id_min, 12);
    CHECK_EQ(r->l.host.id_max, 200);
    CHECK_EQ(r->l.subnet, 1);
    free(r);
}

static void test_dialogue_rejects_a_subnet_above_3_and_a_range_backwards(void)
{
    rig *r = host_rig(2);
    char want[1024];
    rig_text(r);
    rig_type(r, "4\r");
    snprintf(want, sizeof want, "4\n\rError: Invalid subnet.\n\r\n\r%s", PROMPT_SUBNET_2);
    CHECK_STR(rig_text(r), want);
    CHECK_EQ(r->l.mode, RB_M_DIALOG);
    rig_type(r, "0\r");
    rig_text(r);
    rig_type(r, "9\r5\r");
    snprintf(want, sizeof want, "9\n\rend: 5\n\rError: Invalid range.\n\r\n\r%s", PROMPT_RANGE);
    CHECK_STR(rig_text(r), want);
    CHECK_EQ(r->l.mode, RB_M_DIALOG);
    rig_type(r, "5\r5\r");
    CHECK_EQ(r->l.mode, RB_M_HOST); /* a range of one robot */
    CHECK_EQ(r->l.host.id_min, 5);
    CHECK_EQ(r->l.host.id_max, 5);
    CHECK_EQ(r->l.subnet, 0);
    free(r);
}

static void test_dialogue_keeps_ids_as_bytes_and_cr_lf_enters_two_fields(void)
{
    rig *r = host_rig(1);
    rig_type(r, "\r300\r");             /* 300 kept as a byte: 44 */
    CHECK_EQ(r->l.dlg.id_min, 44);
    rig_type(r, "\r");
    CHECK_EQ(r->l.host.id_max, 255);
    free(r);
    r = host_rig(1);
    rig_type(r, "2\r\n");               /* the LF enters the next field, empty */
    CHECK_EQ(r->l.dlg.field, RB_DLG_END);
    CHECK_EQ(r->l.dlg.id_min, 1);
    free(r);
}

int main(void)
{
    RUN(test_crc32_vectors);
    RUN(test_crc_table_of_the_program_area);
    RUN(test_banners_by_state_with_lf_cr);
    RUN(test_erased_state_page_is_invalid);
    RUN(test_normal_rewrites_normal_and_resets_silently);
    RUN(test_dialogue_defaults);
    RUN(test_dialogue_digits_echoed_esc_restarts_others_ignored);
    RUN(test_dialogue_rejects_a_subnet_above_3_and_a_range_backwards);
    RUN(test_dialogue_keeps_ids_as_bytes_and_cr_lf_enters_two_fields);
    return check_report("ronebl console");
}
