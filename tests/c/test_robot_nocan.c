/* test_robot_nocan.c - the robot tests again, with the robot part built
 * without a CAN sink (TP_ROBOT_CAN=0, the tpboot robot image's; mk/firmware.mk
 * builds this test and robot.c with it). */
#include "test_robot.c"
