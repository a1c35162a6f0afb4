/* test_neighbours_portable.c - the neighbour-table tests again, with the
 * plain C lookup a robot runs (on the host, test_neighbours.c uses SSE2). */
#define TP_NBR_PORTABLE 1
#include "test_neighbours.c"
