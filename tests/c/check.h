/* check.h - a tiny unit-test harness for the C tests (no dependencies).
 *
 *   CHECK(cond)            record a failure with file:line if cond is false
 *   CHECK_EQ(a, b)         the same, printing both values (as long long)
 *   RUN(test_fn)           run one test function
 *   return check_report("name");   prints "N passed, N failed", exit code
 */
#ifndef TRIPATROL_CHECK_H
#define TRIPATROL_CHECK_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

static int check_failures_;
static int check_passed_;
static int check_failed_;

#define CHECK(cond)                                                        \
    do {                                                                   \
        if (!(cond)) {                                                     \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__,         \
                    __LINE__, #cond);                                      \
            check_failures_++;                                             \
        }                                                                  \
    } while (0)

#define CHECK_EQ(a, b)                                                     \
    do {                                                                   \
        long long a_ = (long long)(a), b_ = (long long)(b);                \
        if (a_ != b_) {                                                    \
            fprintf(stderr, "%s:%d: CHECK_EQ failed: %s == %s (%lld != %lld)\n", \
                    __FILE__, __LINE__, #a, #b, a_, b_);                   \
            check_failures_++;                                             \
        }                                                                  \
    } while (0)

#define RUN(fn)                                                            \
    do {                                                                   \
        int before_ = check_failures_;                                     \
        fn();                                                              \
        if (check_failures_ == before_)                                    \
            check_passed_++;                                               \
        else {                                                             \
            check_failed_++;                                               \
            fprintf(stderr, "FAILED: %s\n", #fn);                          \
        }                                                                  \
    } while (0)

/* n bytes from 2n hex digits (test vectors written as hex strings) */
static inline void check_unhex(const char *s, uint8_t *out, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        unsigned v;
        sscanf(s + 2 * i, "%2x", &v);
        out[i] = (uint8_t)v;
    }
}

static int check_report(const char *suite)
{
    printf("%s: %d passed, %d failed\n", suite, check_passed_, check_failed_);
    return check_failed_ ? 1 : 0;
}

#endif
