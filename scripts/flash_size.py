#!/usr/bin/env python3
"""Flash footprint of an ARM ELF (sum of the loadable segments placed in flash, 0x0800_0000),
and a check against a limit: `flash_size.py FIRMWARE.elf [LIMIT_KIB]`."""
import struct
import sys


def flash_bytes(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"\x7fELF" or data[4] != 1:
        raise SystemExit(f"{path}: not a 32-bit ELF")
    phoff, = struct.unpack_from("<I", data, 28)
    phentsize, phnum = struct.unpack_from("<HH", data, 42)
    total = 0
    for i in range(phnum):
        p_type, _off, _vaddr, paddr, filesz, _memsz, _flags, _align = struct.unpack_from("<8I", data, phoff + i * phentsize)
        if p_type == 1 and 0x0800_0000 <= paddr < 0x0810_0000:  # PT_LOAD in flash
            total += filesz
    return total


if __name__ == "__main__":
    n = flash_bytes(sys.argv[1])
    limit = float(sys.argv[2]) if len(sys.argv) > 2 else 128
    print(f"{sys.argv[1]}: {n} bytes of flash ({n / 1024:.1f} KiB, limit {limit:g} KiB)")
    sys.exit(0 if n <= limit * 1024 else 1)
