<?xml version="1.0"?>
<!-- c -->
<r a="1 &amp; &#x41;" b='&lt;'>
  <c/><?pi x?><![CDATA[x]]>t&gt;
</r>
