"""Flashing a robot from the host: the serial port (port), the two boot
protocols' host ends (xmodem: an XMODEM-1K sender; stellaris: the
Stellaris serial boot loader protocol's host), what one flash will send (plan),
the HELLO that verifies it (hello), the r-one's own loader (rone) and the
whole `tripatrol flash` operation (session).  Constants come from protocol/boot.json."""
