"""Writes docs/results.md from the experiment pages in docs/results/ (one file to read, every
table and plot in it): the overview first, then each page in order, its headings one level
down and its image links made relative to docs/.

  assemble_results.py [DOCS_DIR]     (default: the repository's docs/)
"""
import os
import re
import sys

ORDER = ["00-overview.md", "exp1-convergence.md", "exp2-imm.md", "opencv-aam.md",
         "exp3-robustness.md", "exp4-shape3d.md", "exp5-cost.md", "exp6-tracking.md",
         "exp7-unseen.md", "exp8-multiview.md", "exp9-wild.md"]


def main():
    docs = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs")
    pages = os.path.join(docs, "results")
    out = ["<!-- written by scripts/eval/assemble_results.py from docs/results/*.md: edit those -->",
           ""]
    for name in ORDER:
        path = os.path.join(pages, name)
        if not os.path.exists(path):
            print("assemble_results: %s missing, skipped" % path, file=sys.stderr)
            continue
        text = open(path).read()
        if name != ORDER[0]:
            text = re.sub(r"^(#+) ", lambda m: "#" + m.group(1) + " ", text, flags=re.M)
        # Image links: relative to docs/results/ in the pages, to docs/ here.
        text = re.sub(r"\]\((?!https?:|/|results/)([^)]+\.png)\)", r"](results/\1)", text)
        out.append(text.rstrip() + "\n")
    tmp = os.path.join(docs, ".results.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(out))
    os.replace(tmp, os.path.join(docs, "results.md"))


if __name__ == "__main__":
    main()
