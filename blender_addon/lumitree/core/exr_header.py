"""Reading what Blender writes into an EXR header, without an image library (stdlib only)."""


def cycles_total_seconds(exr_path: str) -> float:
    """Cycles' own time for a view, from the `cycles.<layer>.total_time` header Blender writes
    ("MM:SS.ss"); 0 when absent. Read from the EXR header without an image library."""
    try:
        with open(exr_path, "rb") as f:
            head = f.read(65536)
    except OSError:
        return 0.0
    key = b"total_time\x00string\x00"
    at = head.find(key)
    if at < 0:
        return 0.0
    at += len(key)
    size = int.from_bytes(head[at:at + 4], "little")
    text = head[at + 4:at + 4 + size].decode("ascii", "replace")
    seconds = 0.0
    for part in text.split(":"):
        try:
            seconds = seconds * 60.0 + float(part)
        except ValueError:
            return 0.0
    return seconds
