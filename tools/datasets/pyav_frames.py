"""PyAV's RGB decode of every mp4 of the LeRobot fixtures, the reference the Rust decoders are held
to (crates/lafm/tests/video.rs: PSNR >= 40 dB per frame, same timestamps).

    .venv-datasets/bin/python tools/datasets/pyav_frames.py crates/lafm/tests/fixtures/lerobot

First it writes two more files beside the datasets, video/h264_bframes.mp4 (B-frames: decode
order differs from presentation order; odd GOP) and video/mpeg4.mp4 (a codec the default build does
not decode). For each FILE.mp4 under the fixtures it writes pyav/FILE.png (the frames stacked top to
bottom, RGB) and pyav/FILE.json (decoder name, width, height, frame times in seconds).
"""

import glob
import json
import os
import sys

import av
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "sim"))


def extra(root):
    y, x = np.mgrid[0:32, 0:48].astype(np.float64)
    for name, codec, opts in (("h264_bframes", "libx264", {"bf": "2", "g": "7", "crf": "16", "x264-params": "b-adapt=0:b-pyramid=0:scenecut=0"}),
                              ("mpeg4", "mpeg4", {})):
        os.makedirs(f"{root}/video", exist_ok=True)
        with av.open(f"{root}/video/{name}.mp4", "w") as o:
            st = o.add_stream(codec, rate=10, options=opts)
            st.width, st.height, st.pix_fmt = 48, 32, "yuv420p"
            for i in range(17):
                blob = np.exp(-((x - 8 - 2 * i) ** 2 + (y - 16) ** 2) / 30.0)
                rgb = np.stack([60 + 160 * blob, 80 + 2 * x, 120 + 100 * blob * (y / 32)], -1).clip(0, 255).astype(np.uint8)
                for p in st.encode(av.VideoFrame.from_ndarray(rgb, format="rgb24")):
                    o.mux(p)
            for p in st.encode(None):
                o.mux(p)


def main(root):
    extra(root)
    for f in sorted(glob.glob(f"{root}/*/videos/**/*.mp4", recursive=True)) + [f"{root}/video/h264_bframes.mp4"]:
        rel = os.path.relpath(f, root)
        with av.open(f) as c:
            s = c.streams.video[0]
            frames = list(c.decode(s))
            name = s.codec_context.name
        rgb = np.concatenate([fr.to_ndarray(format="rgb24") for fr in frames], axis=0)
        times = [float(fr.pts * fr.time_base) for fr in frames]
        out = os.path.join(root, "pyav", rel[:-4])
        os.makedirs(os.path.dirname(out), exist_ok=True)
        img = av.VideoFrame.from_ndarray(rgb, format="rgb24")
        with av.open(out + ".png", "w", format="image2") as o:  # one lossless PNG through PyAV's own encoder
            st = o.add_stream("png")
            st.width, st.height, st.pix_fmt = rgb.shape[1], rgb.shape[0], "rgb24"
            for p in st.encode(img):
                o.mux(p)
            for p in st.encode(None):
                o.mux(p)
        json.dump({"decoder": name, "width": frames[0].width, "height": frames[0].height, "times": times, "pyav": av.__version__},
                  open(out + ".json", "w"), indent=1)
        print(f"{rel}: {len(frames)} frames ({name})")


if __name__ == "__main__":
    main(sys.argv[1])
