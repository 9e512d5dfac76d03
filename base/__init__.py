"""The bottom layer every room may use and that imports no other part of mrptmd: the input-error classes
(``errors``), where the project's folders are (``paths``) and one writer per output folder (``locks``)."""
