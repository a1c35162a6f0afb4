# The firmware's parts and the host C around them, declared once.
#
# The Makefile includes this file before any other fragment; the Python
# build (host/build_core.py, host/setup.py) reads it through host/fwparts.py,
# which understands exactly what is written here: `NAME := words`, comments,
# and lines continued with a backslash.  No make functions or references in
# this file: what is derived from these lists (include dirs, source globs)
# is derived in the Makefile and in build_core.py.
#
# A part is a folder firmware/<part> with include/tripatrol/*.h and
# src/*.c.  A new file in a part needs no edit anywhere; a new part is one
# word on one of these lines.

# Linked by every robot image, and by the host's C core in its one
# translation unit: core (the patrol, hardware-free), log (the robot's
# logger), port (what a platform supplies), robot (the round loop over the
# port), tether (a QEMU robot's link to the emulator, linked by both ends).
PARTS_ROBOT := core log port robot tether

# The patroller's navigation: the host's C core and the C tests link it
# (in the one unit), a robot image where its board asks for it.
PARTS_NAV := nav

# Linked by the host's C core always, each file a translation unit of its
# own (their files keep static helpers of the same name, which one unit
# cannot hold), and by a robot image only where its board asks: the boot
# loader's logic, the crypto, the swarm re-flash.
PARTS_FLASH := boot crypto reflash

# The portable arithmetic of the r-one drivers that the navigation and the
# emulator's physics use: the robot's own files, in the host's one unit
# (their folders are include dirs).
HOST_DRIVER_SRC := firmware/drivers/rone_motor/rone_motion.c \
                   firmware/drivers/rone_motor/rone_odom.c \
                   firmware/drivers/rone_ir/rone_ir.c

# The host's fast id lookups (SSE2, NEON): the header of the host's C
# (HOST_UNIT_DIRS) that the core's idmatch.h includes where a build defines
# TP_IDMATCH_SIMD as its name (every host build of the core; a robot's never).
HOST_SIMD_HEADER := idmatch_simd.h

# Host-only C: every .c of these folders in the one unit (host/csrc), and
# the stand-in for the r-one's own loader, its files (rb_*.c) units of
# their own (host/ronebl; its host programs are not in the core).
HOST_UNIT_DIRS := host/csrc
HOST_SEPARATE_DIRS := host/ronebl
HOST_SEPARATE_PREFIX := rb_
