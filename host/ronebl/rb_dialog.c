/* rb_dialog.c - the HOST mode's serial dialogue: the subnet, then the
 * range of robot ids (ronebl.h, boot.json "lines"). */
#include "ronebl.h"

#define RB_ESC 0x1Bu

static void prompt_subnet(const rb_dialog *d, rb_out *o)
{
    rb_text(o, TP_RONEBL_LINE_SUBNET_PROMPT);
    rb_dec(o, d->subnet_word);
    rb_text(o, TP_RONEBL_LINE_SUBNET_PROMPT_1 "\n" TP_RONEBL_LINE_SUBNET_INPUT);
}

static void prompt_range(rb_out *o)
{
    rb_text(o, TP_RONEBL_LINE_RANGE_PROMPT);
    rb_dec(o, TP_RONEBL_ID_MIN_DEFAULT);
    rb_text(o, TP_RONEBL_LINE_RANGE_PROMPT_1);
    rb_dec(o, TP_RONEBL_ID_MAX_DEFAULT);
    rb_text(o, TP_RONEBL_LINE_RANGE_PROMPT_2 "\n" TP_RONEBL_LINE_RANGE_START);
}

void rb_dialog_init(rb_dialog *d, uint32_t subnet_word, rb_out *o)
{
    d->field = RB_DLG_SUBNET;
    d->has = 0;
    d->value = 0;
    d->subnet_word = subnet_word;
    d->subnet = 0;
    d->id_min = TP_RONEBL_ID_MIN_DEFAULT;
    d->id_max = TP_RONEBL_ID_MAX_DEFAULT;
    prompt_subnet(d, o);
}

/* CR or LF: the field is entered (empty: its default, printed) */
static int enter(rb_dialog *d, rb_out *o)
{
    const int has = d->has;
    const uint32_t v = d->value;
    d->has = 0;
    d->value = 0;
    switch (d->field) {
    case RB_DLG_SUBNET:
        if (!has) {
            d->subnet = d->subnet_word;
            rb_dec(o, d->subnet_word);
        } else {
            d->subnet = v & 3u;
        }
        rb_text(o, "\n");
        if (has && v > 3u) {
            rb_text(o, TP_RONEBL_LINE_SUBNET_INVALID "\n\n");
            prompt_subnet(d, o);
            return 0;
        }
        d->field = RB_DLG_START;
        prompt_range(o);
        return 0;
    case RB_DLG_START:
        d->id_min = has ? (uint8_t)v : (uint8_t)TP_RONEBL_ID_MIN_DEFAULT; /* ronebl keeps a byte */
        if (!has)
            rb_dec(o, d->id_min);
        rb_text(o, "\n" TP_RONEBL_LINE_RANGE_END);
        d->field = RB_DLG_END;
        return 0;
    case RB_DLG_END:
        d->id_max = has ? (uint8_t)v : (uint8_t)TP_RONEBL_ID_MAX_DEFAULT;
        if (!has)
            rb_dec(o, d->id_max);
        rb_text(o, "\n");
        if (d->id_max < d->id_min) {
            rb_text(o, TP_RONEBL_LINE_RANGE_INVALID "\n\n");
            d->field = RB_DLG_START;
            prompt_range(o);
            return 0;
        }
        rb_text(o, "\n");
        d->field = RB_DLG_DONE;
        return 1;
    default:
        return 1;
    }
}

int rb_dialog_byte(rb_dialog *d, uint8_t b, rb_out *o)
{
    if (d->field == RB_DLG_DONE)
        return 1;
    if (b >= '0' && b <= '9') {
        rb_put(o, b); /* echoed */
        d->value = d->value * 10u + (uint32_t)(b - '0');
        d->has = 1;
        return 0;
    }
    if (b == RB_ESC) { /* start the number again, on a new line, no prompt */
        rb_text(o, "\n");
        d->has = 0;
        d->value = 0;
        return 0;
    }
    if (b == '\r' || b == '\n')
        return enter(d, o);
    return 0; /* anything else is ignored, not echoed */
}
