/* test_triangles_portable.c - the triangle-table tests again, with the
 * plain C lookup a robot runs (on the host, test_triangles.c uses SSE2:
 * tripatrol/idmatch.h). */
#define TP_IDMATCH_PORTABLE 1
#include "test_triangles.c"
