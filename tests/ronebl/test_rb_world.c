/* test_rb_world.c - a swarm programmed by the ronebl stand-in's radio
 * (rb_world.h): who finishes, who is given up, who never joins. */
#include "rb_world.h"
#include "rbrig.h"

static uint8_t old_img[60000], new_img[50000];
static uint8_t text[1 << 20];

static void images(void)
{
    uint32_t i, s = 7;
    for (i = 0; i < sizeof old_img; i++) {
        s = s * 1103515245u + 12345u;
        old_img[i] = (uint8_t)(s >> 16);
    }
    memcpy(new_img, old_img, sizeof new_img);
    for (i = 5000; i < 9000; i++) /* segments 1 and 2 change; the rest of the new image is the old */
        new_img[i] ^= 0x5A;
}

static rb_world *world(int robots, int first, double loss, uint64_t seed, const char *dialogue, void **mem)
{
    rb_world_cfg c;
    rb_world *w = (rb_world *)calloc(1, rb_world_sizeof());
    memset(&c, 0, sizeof c);
    c.robots = robots;
    c.first_id = first;
    c.host_id = 200;
    c.app_subnet = 1;
    c.loss = loss;
    c.seed = seed;
    c.image = new_img;
    c.image_len = sizeof new_img;
    c.old_image = old_img;
    c.old_len = sizeof old_img;
    c.dialogue = dialogue;
    *mem = malloc(rb_world_mem_size(&c)); /* malloc aligns for any type */
    CHECK_EQ(rb_world_init(w, &c, *mem, rb_world_mem_size(&c)), 0);
    return w;
}

static void test_sixteen_robots_no_loss_all_finish(void)
{
    void *mem;
    rb_world *w = world(16, 1, 0.0, 1, "\r\r16\r", &mem);
    rb_world_totals t;
    rb_world_info in;
    uint32_t len = 0;
    int i;
    CHECK_EQ(rb_world_run(w, 3600000u, text, sizeof text, &len), 1);
    rb_world_totals_of(w, &t);
    /* the host's program area: 49 KB of the new image padded to 50 KB, then
     * the old image's last 10 KB: segments 1, 2 (changed) and 12 (the pad) differ */
    CHECK_EQ(t.segments_differ, 3);
    CHECK_EQ(t.image_packets, 3 * 147);
    for (i = 0; i < 16; i++) {
        CHECK_EQ(rb_world_robot(w, i, &in), 0);
        CHECK(in.finished);
        CHECK(in.matches);
        CHECK_EQ(in.where, RB_W_REBOOTED);
    }
    CHECK_EQ(t.sent.program_time, 75);
    CHECK_EQ(t.sent.reboot, 50);
    CHECK_EQ(t.sent.segments, 3 * 147); /* robot 1 asks for each; the others listen in */
    text[len] = 0;
    CHECK(strstr((char *)text, "Querying robot 16.") != NULL);
    CHECK(strstr((char *)text, "Broadcasting reboot command") != NULL);
    CHECK(strstr((char *)text, "timed out") == NULL);
    free(mem);
    free(w);
}

static void test_thirty_percent_loss(void)
{
    void *mem;
    rb_world *w = world(16, 1, 0.3, 3, "\r\r16\r", &mem);
    rb_world_totals t;
    rb_world_info in;
    uint32_t len = 0;
    int i, finished = 0, given_up = 0;
    CHECK_EQ(rb_world_run(w, 3600000u, text, sizeof text, &len), 1);
    rb_world_totals_of(w, &t);
    text[len] = 0;
    for (i = 0; i < 16; i++) {
        rb_world_robot(w, i, &in);
        finished += in.finished;
        CHECK(in.finished == in.matches);
        /* an unfinished robot stays in ronebl: REBOOT ignored */
        if (!in.finished)
            CHECK_EQ(in.where, RB_W_LOADER);
    }
    given_up = count_of((char *)text, "timed out");
    CHECK(finished >= 1);
    CHECK(t.lost > 0);
    printf("  30%% loss: %d of 16 finished, %d timed out, %u packets for %u image packets\n", finished,
           given_up, (unsigned)(t.sent.program_time + t.sent.crc_table + t.sent.query + t.sent.segments +
                                t.sent.reboot + t.sent.replies),
           (unsigned)t.image_packets);
    free(mem);
    free(w);
}

static void test_out_of_range_to_limbo_and_identical_robot_finishes_at_once(void)
{
    void *mem;
    rb_world *w = world(4, 1, 0.0, 1, "\r2\r3\r", &mem);
    rb_world_info in;
    uint32_t len = 0;
    CHECK_EQ(rb_world_run(w, 3600000u, text, sizeof text, &len), 1);
    rb_world_robot(w, 0, &in); /* id 1: out of [2, 3] */
    CHECK_EQ(in.where, RB_W_REBOOTED); /* LIMBO, then REBOOT */
    CHECK(!in.finished);
    CHECK(!in.matches);
    rb_world_robot(w, 1, &in);
    CHECK(in.finished);
    rb_world_robot(w, 3, &in); /* id 4: LIMBO too */
    CHECK(!in.finished);
    free(mem);
    free(w);
}

static void test_bad_configurations_refused(void)
{
    rb_world_cfg c;
    rb_world *w = (rb_world *)calloc(1, rb_world_sizeof());
    static uint64_t mem[8];
    memset(&c, 0, sizeof c);
    c.robots = 2;
    c.first_id = 255; /* 255 + 2 > 256 */
    CHECK_EQ(rb_world_init(w, &c, mem, sizeof mem), -1);
    c.first_id = 1;
    c.loss = 1.0;
    CHECK_EQ(rb_world_init(w, &c, mem, sizeof mem), -1);
    c.loss = 0;
    CHECK_EQ(rb_world_init(w, &c, mem, sizeof mem), -1); /* mem too small */
    free(w);
}

int main(void)
{
    images();
    RUN(test_sixteen_robots_no_loss_all_finish);
    RUN(test_thirty_percent_loss);
    RUN(test_out_of_range_to_limbo_and_identical_robot_finishes_at_once);
    RUN(test_bad_configurations_refused);
    return check_report("ronebl world");
}
