"""The layers a pile.png keeps: along six verticals (2 to 50% of the slope), the runs of dark
pixels in the picture against the large layers of pile.npy in the column under each (runs
thinner than a fifth of the wavelength merged into their neighbours). Usage:

    python3 benches/picture_layers.py RUN_FOLDER

The run must have drawn its bare picture (`--set output.annotate=false`): the script maps
the pile's columns onto the picture's whole width.

Needs numpy; reads pile.png, pile.npy and summary.json, writes nothing (docs/model.md,
"Pictures")."""
import json, sys, zlib, struct
import numpy as np

def read_png(path):
    data = open(path, 'rb').read()
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    pos, idat, w, h = 8, b'', 0, 0
    while pos < len(data):
        n, = struct.unpack('>I', data[pos:pos+4]); kind = data[pos+4:pos+8]
        body = data[pos+8:pos+8+n]; pos += 12 + n
        if kind == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', body[:10]); assert (depth, ctype) == (8, 2)
        elif kind == b'IDAT':
            idat += body
    raw = zlib.decompress(idat); stride = 3 * w
    out = np.zeros((h, stride), np.uint8); prev = np.zeros(stride, np.int32)
    for y in range(h):
        f = raw[y*(stride+1)]; line = np.frombuffer(raw, np.uint8, stride, y*(stride+1)+1).astype(np.int32)
        cur = np.zeros(stride, np.int32)
        if f == 0: cur = line
        elif f == 2: cur = (line + prev) & 255
        else:
            for x in range(stride):
                a = cur[x-3] if x >= 3 else 0; b = prev[x]; c = prev[x-3] if x >= 3 else 0
                if f == 1: p = a
                elif f == 3: p = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2*c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (line[x] + p) & 255
        out[y] = cur; prev = cur
    return out.reshape(h, w, 3)

def runs(flags):
    """Number of runs of True."""
    f = np.asarray(flags, np.int8)
    return int(((f[1:] == 1) & (f[:-1] == 0)).sum() + (f[0] == 1 if len(f) else 0))

run = sys.argv[1]
img = read_png(f'{run}/pile.png')
pile = np.load(f'{run}/pile.npy')
s = json.load(open(f'{run}/summary.json'))
if s['config']['output'].get('annotate', False):
    sys.exit(f'{run}: pile.png is annotated; run with --set output.annotate=false for the bare picture')
H, W = img.shape[:2]; rows, L = pile.shape
lam = s['wavelength']
print(f'{run}: picture {W}x{H}, pile {L} columns x {rows} rows, wavelength {lam:.1f}, layer_pairs {s["layer_pairs"]:.1f}')
tot_seen = tot_true = 0
for frac in [0.02, 0.1, 0.2, 0.3, 0.4, 0.5]:
    i = int(frac * L); x = int((i + 0.5) / L * W)
    col = pile[:, i]
    # large layers of the pile column, runs of large (2) of at least a fifth of a wavelength
    seq = col[(col == 1) | (col == 2)]
    # merge thin streaks: run-length, drop runs < lam/5
    vals, lens = [], []
    for v in seq:
        if vals and vals[-1] == v: lens[-1] += 1
        else: vals.append(v); lens.append(1)
    keep = [(v, n) for v, n in zip(vals, lens) if n >= lam / 5]
    merged = []
    for v, n in keep:
        if merged and merged[-1] == v: continue
        merged.append(v)
    true_pairs = sum(1 for v in merged if v == 2)
    px = img[:, x, :].astype(int)
    grey = px.mean(axis=1)
    sat = (px.max(axis=1) - px.min(axis=1))
    inpile = (sat < 10) & (grey < 200)   # black..grey, not white, not brown substrate
    g = grey[inpile]
    # Dark and light: within a quarter of the contrast of black (0) and grey (160);
    # pixels between are skipped. A dark run is counted once the vertical goes
    # from light to dark.
    cls = [1 if v < 40 else 0 for v in g if v < 40 or v > 120]
    seen = runs(cls)
    tot_seen += seen; tot_true += true_pairs
    print(f'  column {i} (x = {x}): {true_pairs} large layers in the pile, {seen} dark runs in the picture; {len(g)} pixels, {np.mean((g > 5) & (g < 155)):.2f} of them mixed')
print(f'  total: {tot_seen} dark runs for {tot_true} large layers ({tot_seen / max(tot_true, 1):.2f})')
