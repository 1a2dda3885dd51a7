// Files dragged over the page, for the page's lifetime: a drop uploads them
// (editors only; for anyone else the drop is swallowed so the browser does
// not open the file).

// shade: the element shown while files are over the page; editor(): whether
// this page may edit; notices: the page's; upload(files): takes the drop.
export function dropUploads({ shade, editor, notices, upload }) {
  let depth = 0;
  const hasFiles = (e) => [...(e.dataTransfer?.types || [])].includes('Files');
  window.addEventListener('dragenter', (e) => {
    if (!hasFiles(e)) return;
    depth += 1;
    shade.hidden = !editor();
  });
  window.addEventListener('dragleave', (e) => {
    if (!hasFiles(e)) return;
    depth = Math.max(0, depth - 1);
    if (depth === 0) shade.hidden = true;
  });
  window.addEventListener('dragover', (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    e.dataTransfer.dropEffect = editor() ? 'copy' : 'none';
  });
  window.addEventListener('drop', (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    depth = 0;
    shade.hidden = true;
    if (!editor()) {
      notices.show('Only an editor link can upload files.');
      return;
    }
    upload([...e.dataTransfer.files]);
  });
}
